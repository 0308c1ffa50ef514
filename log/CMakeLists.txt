# log/: the MCAP container (log/mcap/), the message schemas (log/schemas/), semexp's channels.
semexp_module(NAME semexp_log
  DEPS Threads::Threads
  PRIVATE_DEPS PkgConfig::ZSTD PkgConfig::LZ4 ZLIB::ZLIB)
# The fuzz build instruments the library itself, so libFuzzer sees coverage inside the readers
# and the sanitizers check them (fuzz/ links the fuzzer runtime).
if(SEMEXP_FUZZ)
  target_compile_options(semexp_log PRIVATE -fsanitize=fuzzer-no-link,address,undefined)
endif()
