// The @mcap/core baseline of bench/log/mcap_bench.cpp: writes the same frames with McapWriter
// (zstd level 1 via @foxglove/wasm-zstd, lz4 frames via lz4js, 4 MiB chunks) to a file and reads
// them back with McapIndexedReader + @mcap/support's decompression, on one thread.
// "codec_mb_s" times the compressor alone on the payload cut into 4 MiB pieces.
//   node bench_mcap_core.js PAYLOAD FRAMES DIR   -> {"lz4": {"write_mb_s", "read_mb_s",
//                                                    "codec_mb_s"}, ...}
"use strict";
const fs = require("node:fs");
const path = require("node:path");
const { McapIndexedReader, McapWriter } = require("@mcap/core");
const { loadDecompressHandlers } = require("@mcap/support");
const zstd = require("@foxglove/wasm-zstd");
const lz4js = require("lz4js");

const W = 320, H = 240;
// Process CPU seconds (user + system), like the C++ side's thread CPU time.
function cpu() {
  const u = process.cpuUsage();
  return (u.user + u.system) / 1e6;
}
const SIZES = [W * H * 3, W * H * 2, W * H * 2];

async function write(file, payload, frames, compressChunk) {
  const fd = fs.openSync(file, "w");
  let pos = 0n;
  const writable = {
    position: () => pos,
    write: async (buf) => { fs.writeSync(fd, buf); pos += BigInt(buf.byteLength); },
  };
  const t0 = cpu();
  const w = new McapWriter({ writable, chunkSize: 4 * 1024 * 1024, compressChunk });
  await w.start({ profile: "semexp/1", library: "@mcap/core" });
  const s = await w.registerSchema({ name: "foxglove.RawImage", encoding: "protobuf", data: new Uint8Array() });
  const ch = [];
  for (const t of ["/camera/rgb", "/camera/depth", "/camera/mask"]) {
    ch.push(await w.registerChannel({ schemaId: s, topic: t, messageEncoding: "raw", metadata: new Map() }));
  }
  let off = 0;
  for (let f = 0; f < frames; f++) {
    const t = 1_000_000_000n + BigInt(f) * 33_333_333n;
    for (let k = 0; k < 3; k++) {
      const data = payload.subarray(off, off + SIZES[k]);
      off += SIZES[k];
      await w.addMessage({ channelId: ch[k], sequence: f, logTime: t, publishTime: t, data });
    }
  }
  await w.end();
  fs.closeSync(fd);
  return cpu() - t0;
}

async function read(file, handlers) {
  const t0 = cpu();
  const fd = fs.openSync(file, "r");
  const size = fs.fstatSync(fd).size;
  const readable = {
    size: async () => BigInt(size),
    read: async (offset, length) => {
      const buf = Buffer.allocUnsafe(Number(length));
      fs.readSync(fd, buf, 0, Number(length), Number(offset));
      return buf;
    },
  };
  const r = await McapIndexedReader.Initialize({ readable, decompressHandlers: handlers });
  let n = 0, check = 0;
  for await (const m of r.readMessages()) {
    n += m.data.byteLength;
    check += m.data[m.data.byteLength >> 1];
  }
  fs.closeSync(fd);
  if (check < 0) console.error("impossible");
  return [cpu() - t0, n];
}

async function main() {
  const [payloadPath, framesArg, dir] = process.argv.slice(2);
  const frames = Number(framesArg);
  const payload = new Uint8Array(fs.readFileSync(payloadPath));
  const mb = payload.byteLength / 1e6;
  await zstd.isLoaded;
  const handlers = await loadDecompressHandlers();
  const codecs = {
    lz4: (data) => ({ compression: "lz4", compressedData: Uint8Array.from(lz4js.compress(data)) }),
    zstd: (data) => ({ compression: "zstd", compressedData: zstd.compress(data, 1) }),
  };
  const out = {};
  for (const [name, fn] of Object.entries(codecs)) {
    const file = path.join(dir, `mcap_core_bench_${name}.mcap`);
    let wbest = Infinity, rbest = Infinity;
    for (let rep = 0; rep < 3; rep++) {
      wbest = Math.min(wbest, await write(file, payload, frames, fn));
      const [t, n] = await read(file, handlers);
      if (n !== payload.byteLength) throw new Error(`read ${n} of ${payload.byteLength} bytes`);
      rbest = Math.min(rbest, t);
    }
    let cbest = Infinity;
    for (let rep = 0; rep < 3; rep++) {
      const t0 = cpu();
      let n = 0;
      for (let at = 0; at < payload.byteLength; at += 4 << 20) {
        n += fn(payload.subarray(at, Math.min(payload.byteLength, at + (4 << 20)))).compressedData.byteLength;
      }
      cbest = Math.min(cbest, cpu() - t0);
      if (n === 0) throw new Error("nothing compressed");
    }
    out[name] = {
      write_mb_s: mb / wbest, read_mb_s: mb / rbest, codec_mb_s: mb / cbest,
      size_mb: fs.statSync(file).size / 1e6,
    };
  }
  console.log(JSON.stringify(out));
}

main().catch((e) => { console.error(e.stack || String(e)); process.exit(1); });
