// Interop of semexp's MCAP implementation with @mcap/core (+ @mcap/support's decompression).
//   node interop.js node_reads_semexp TOOL WORKDIR   @mcap/core reads semexp's zstd and lz4 files
//   node interop.js semexp_reads_node TOOL WORKDIR   semexp reads files @mcap/core's McapWriter wrote
// TOOL is build/tests/log_mcap/mcap_interop_tool. Exit 0 on success, 1 with a message otherwise.
"use strict";
const fs = require("node:fs");
const path = require("node:path");
const { execFileSync } = require("node:child_process");

function need(name) {
  try {
    return require(name);
  } catch (e) {
    console.error(
      `interop: cannot load ${name} (${e.code}): run "npm ci" in tests/node first`);
    process.exit(1);
  }
}
const { McapIndexedReader, McapStreamReader, McapWriter } = need("@mcap/core");
const { loadDecompressHandlers } = need("@mcap/support");
const zstd = need("@foxglove/wasm-zstd");
const lz4js = need("lz4js");

function fail(msg) {
  console.error(`interop: ${msg}`);
  process.exit(1);
}

// An IReadable over a whole file in memory.
function readableOf(bytes) {
  return {
    size: async () => BigInt(bytes.byteLength),
    read: async (offset, length) => bytes.subarray(Number(offset), Number(offset + length)),
  };
}

function summarize(topics, messages) {
  const out = {};
  for (const [topic, s] of [...topics.entries()].sort()) {
    out[topic] = {
      count: s.count, first: String(s.first), last: String(s.last), schema: s.schema,
      bytes_sum: String(s.bytesSum),
    };
  }
  return { messages, topics: out };
}

function sameJson(a, b) {
  return JSON.stringify(sortKeys(a)) === JSON.stringify(sortKeys(b));
}
function sortKeys(v) {
  if (Array.isArray(v)) return v.map(sortKeys);
  if (v && typeof v === "object") {
    return Object.fromEntries(Object.keys(v).sort().map((k) => [k, sortKeys(v[k])]));
  }
  return v;
}

async function nodeReadsSemexp(tool, workdir) {
  const written = JSON.parse(execFileSync(tool, ["write", workdir], { encoding: "utf8" }));
  const handlers = await loadDecompressHandlers();
  for (const compression of ["zstd", "lz4"]) {
    const { path: file, expect } = written[compression];
    const bytes = new Uint8Array(fs.readFileSync(file));
    // Indexed: summary, chunk indexes, messages in log-time order.
    const reader = await McapIndexedReader.Initialize({
      readable: readableOf(bytes), decompressHandlers: handlers });
    if (reader.header.profile !== "semexp/1") fail(`${file}: profile ${reader.header.profile}`);
    for (const ci of reader.chunkIndexes) {
      if (ci.compression !== compression) fail(`${file}: chunk compression ${ci.compression}`);
    }
    if (reader.chunkIndexes.length < 2) fail(`${file}: expected several chunks`);
    const topics = new Map();
    let n = 0;
    let last = 0n;
    for await (const m of reader.readMessages()) {
      const ch = reader.channelsById.get(m.channelId);
      const schema = reader.schemasById.get(ch.schemaId);
      const s = topics.get(ch.topic) ?? { count: 0, first: m.logTime, last: m.logTime,
        schema: schema ? schema.name : "", bytesSum: 0 };
      s.count++;
      if (m.logTime < s.first) s.first = m.logTime;
      if (m.logTime > s.last) s.last = m.logTime;
      for (const b of m.data) s.bytesSum += b;
      topics.set(ch.topic, s);
      if (m.logTime < last) fail(`${file}: @mcap/core returned messages out of log-time order`);
      last = m.logTime;
      n++;
    }
    const got = summarize(topics, n);
    if (!sameJson(got, expect)) {
      fail(`${file}: @mcap/core read ${JSON.stringify(got)} but semexp wrote ${JSON.stringify(expect)}`);
    }
    const stats = reader.statistics;
    if (!stats || Number(stats.messageCount) !== expect.messages) fail(`${file}: statistics ${stats}`);
    // Streamed, with CRC validation: every record parses and the file ends cleanly.
    const stream = new McapStreamReader({ decompressHandlers: handlers, validateCrcs: true });
    stream.append(bytes);
    let messages = 0;
    let rec;
    while ((rec = stream.nextRecord())) if (rec.type === "Message") messages++;
    if (!stream.done()) fail(`${file}: @mcap/core's stream reader did not reach the end`);
    if (messages !== expect.messages) fail(`${file}: stream reader saw ${messages} messages`);
    console.log(`${path.basename(file)}: @mcap/core reads ${n} messages on ` +
                `${Object.keys(got.topics).length} topics, ${reader.chunkIndexes.length} ${compression} chunks`);
  }
}

// A file written by @mcap/core's McapWriter, and what it holds.
async function writeWithMcapCore(file, compression) {
  const chunks = [];
  const writable = {
    position: () => BigInt(chunks.reduce((a, c) => a + c.byteLength, 0)),
    write: async (buf) => { chunks.push(Buffer.from(buf)); },
  };
  let compressChunk;
  if (compression === "zstd") {
    await zstd.isLoaded;
    compressChunk = (data) => ({ compression: "zstd", compressedData: zstd.compress(data, 1) });
  } else if (compression === "lz4") {
    compressChunk = (data) => ({ compression: "lz4", compressedData: Uint8Array.from(lz4js.compress(data)) });
  }
  const w = new McapWriter({ writable, chunkSize: 32 * 1024, compressChunk });
  await w.start({ profile: "mcap-core-test", library: "@mcap/core" });
  const img = await w.registerSchema({ name: "test.Image", encoding: "raw", data: new Uint8Array([1, 2]) });
  const cam = await w.registerChannel({ schemaId: img, topic: "/cam", messageEncoding: "raw", metadata: new Map() });
  const imu = await w.registerChannel({ schemaId: 0, topic: "/imu", messageEncoding: "json", metadata: new Map([["rate", "200"]]) });
  // A channel without messages: McapWriter writes it in the summary only, which doctor accepts.
  await w.registerChannel({ schemaId: img, topic: "/unused", messageEncoding: "raw", metadata: new Map() });
  const topics = new Map();
  let n = 0;
  let x = 12345;
  const rnd = () => { x = (x * 1103515245 + 12345) % 2147483648; return x; };
  for (let i = 0; i < 200; i++) {
    const entries = [[cam, "/cam", "test.Image", 1500], [imu, "/imu", "", 40]];
    for (const [ch, topic, schema, size] of entries) {
      const t = 5_000_000_000n + BigInt(i) * 10_000_000n + (topic === "/imu" ? -3_000_000n : 0n);
      const data = new Uint8Array(size);
      for (let k = 0; k < size; k++) data[k] = rnd() & 0xff;
      await w.addMessage({ channelId: ch, sequence: i, logTime: t, publishTime: t, data });
      const s = topics.get(topic) ?? { count: 0, first: t, last: t, schema, bytesSum: 0 };
      s.count++;
      if (t < s.first) s.first = t;
      if (t > s.last) s.last = t;
      for (const b of data) s.bytesSum += b;
      topics.set(topic, s);
      n++;
    }
  }
  await w.addMetadata({ name: "m", metadata: new Map([["k", "v"]]) });
  await w.addAttachment({ name: "a.txt", logTime: 1n, createTime: 2n, mediaType: "text/plain", data: new Uint8Array([104, 105]) });
  await w.end();
  fs.writeFileSync(file, Buffer.concat(chunks));
  return summarize(topics, n);
}

async function semexpReadsNode(tool, workdir) {
  for (const compression of ["", "zstd", "lz4"]) {
    const file = path.join(workdir, `mcap_core_${compression || "none"}.mcap`);
    const expect = await writeWithMcapCore(file, compression);
    const expectFile = `${file}.json`;
    fs.writeFileSync(expectFile, JSON.stringify(expect));
    try {
      process.stdout.write(execFileSync(tool, ["check", file, expectFile], { encoding: "utf8" }));
    } catch (e) {
      fail(`semexp could not read ${file}:\n${e.stderr || e.message}`);
    }
  }
}

async function main() {
  const [mode, tool, workdir] = process.argv.slice(2);
  if (!mode || !tool || !workdir) fail("usage: interop.js node_reads_semexp|semexp_reads_node TOOL WORKDIR");
  if (!fs.existsSync(tool)) fail(`${tool} not found (build the mcap_interop_tool target)`);
  fs.mkdirSync(workdir, { recursive: true });
  if (mode === "node_reads_semexp") await nodeReadsSemexp(tool, workdir);
  else if (mode === "semexp_reads_node") await semexpReadsNode(tool, workdir);
  else fail(`unknown mode ${mode}`);
}

main().catch((e) => fail(e.stack || String(e)));
