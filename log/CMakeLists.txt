# log/: the MCAP container (log/mcap/), the message schemas (log/schemas/), semexp's channels.
semexp_module(NAME semexp_log
  DEPS Threads::Threads
  PRIVATE_DEPS PkgConfig::ZSTD PkgConfig::LZ4 ZLIB::ZLIB)
