// Validates the Foxglove channels of a semexp log against @foxglove/schemas, with tools nobody
// on the project wrote: the log is read with @mcap/core (+ @mcap/support decompression), each
// Foxglove channel's schema (the FileDescriptorSet stored in the log) is loaded with protobufjs,
// and compared field by field (names, numbers, types, labels, enums) with the reference
// protobuf definitions that @foxglove/schemas generates; sample messages are decoded with the
// reference definitions and checked for what Foxglove's panels need.
//
// usage: node tests/node/foxglove/validate_foxglove.mjs LOG.mcap
// Exit 0 when everything holds, 1 on any failure (each printed as "FAIL: ...").

import { readFile } from "node:fs/promises";
import { createRequire } from "node:module";
import path from "node:path";
import { fileURLToPath } from "node:url";

const here = path.dirname(fileURLToPath(import.meta.url));
// The packages live in tests/node/node_modules (tests/node/package.json).
const require = createRequire(path.join(here, "..", "package.json"));

function need(name) {
  try {
    return require(name);
  } catch (e) {
    console.error(
      `FAIL: npm package ${name} is not installed (${e.code ?? e.message}); run "npm ci" in tests/node`,
    );
    process.exit(1);
  }
}

const mcapCore = need("@mcap/core");
const mcapSupport = need("@mcap/support");
const foxgloveInternal = need("@foxglove/schemas/internal");
const protobufjs = need("protobufjs");

const file = process.argv[2];
if (!file) {
  console.error("FAIL: usage: validate_foxglove.mjs LOG.mcap");
  process.exit(1);
}

let failures = 0;
function fail(msg) {
  failures++;
  console.log(`FAIL: ${msg}`);
}
function pass(msg) {
  console.log(`PASS: ${msg}`);
}

// --- Reference definitions from @foxglove/schemas -------------------------------------------
function referenceRoot() {
  const root = new protobufjs.Root();
  for (const wkt of ["google/protobuf/timestamp.proto", "google/protobuf/duration.proto"]) {
    root.addJSON(protobufjs.common[wkt].nested);
  }
  const enums = Object.values(foxgloveInternal.foxgloveEnumSchemas);
  for (const schema of Object.values(foxgloveInternal.foxgloveMessageSchemas)) {
    const nested = enums.filter((e) => e.parentSchemaName === schema.name);
    const text = foxgloveInternal.generateProto(schema, nested);
    protobufjs.parse(text, root, { keepCase: true });
  }
  root.resolveAll();
  return root;
}

function fieldSignature(field) {
  field.resolve();
  const type = field.resolvedType ? field.resolvedType.fullName.replace(/^\./, "") : field.type;
  return { id: field.id, type, repeated: field.repeated, map: field.map === true };
}

// Compares our type (from the log) with the reference type, recursing into message and enum
// types; `seen` stops at types already compared.
function compareTypes(ours, ref, where, seen) {
  const key = ref.fullName;
  if (seen.has(key)) return;
  seen.add(key);
  if (ref instanceof protobufjs.Enum) {
    if (!(ours instanceof protobufjs.Enum)) return fail(`${where}: ${key} should be an enum`);
    for (const [name, value] of Object.entries(ref.values)) {
      if (ours.values[name] !== value) fail(`${where}: enum value ${name} = ${ours.values[name]}, reference ${value}`);
    }
    for (const name of Object.keys(ours.values)) {
      if (!(name in ref.values)) fail(`${where}: extra enum value ${name}`);
    }
    return;
  }
  if (!(ours instanceof protobufjs.Type)) return fail(`${where}: ${key} should be a message`);
  for (const refField of ref.fieldsArray) {
    const ourField = ours.fields[refField.name];
    if (!ourField) {
      fail(`${where}.${refField.name}: missing`);
      continue;
    }
    const a = fieldSignature(ourField);
    const b = fieldSignature(refField);
    if (JSON.stringify(a) !== JSON.stringify(b)) {
      fail(`${where}.${refField.name}: ${JSON.stringify(a)}, reference ${JSON.stringify(b)}`);
      continue;
    }
    if (refField.resolvedType) {
      compareTypes(ourField.resolvedType, refField.resolvedType, `${where}.${refField.name}`, seen);
    }
  }
  for (const ourField of ours.fieldsArray) {
    if (!ref.fields[ourField.name]) fail(`${where}.${ourField.name}: not in the reference schema`);
  }
}

// --- Checks of decoded sample messages --------------------------------------------------------
const kBytesPerPixel = { rgb8: 3, bgr8: 3, rgba8: 4, bgra8: 4, mono8: 1, "8UC1": 1, "8UC3": 3, mono16: 2, "16UC1": 2, "32FC1": 4 };

function unitQuaternion(q, where) {
  const n = Math.hypot(q?.x ?? 0, q?.y ?? 0, q?.z ?? 0, q?.w ?? 0);
  if (Math.abs(n - 1) > 1e-6) fail(`${where}: quaternion norm ${n}`);
}
function colorOk(c, where) {
  for (const k of ["r", "g", "b", "a"]) {
    const v = c?.[k] ?? 0;
    if (!(v >= 0 && v <= 1)) fail(`${where}: colour ${k} = ${v} outside [0, 1]`);
  }
}
function timestampOk(t, where) {
  if (!t) return fail(`${where}: no timestamp`);
  if (!(t.nanos >= 0 && t.nanos < 1e9)) fail(`${where}: timestamp nanos ${t.nanos}`);
}

const checks = {
  "foxglove.RawImage": (m, where) => {
    timestampOk(m.timestamp, where);
    if (!m.frame_id) fail(`${where}: empty frame_id`);
    const bpp = kBytesPerPixel[m.encoding];
    if (!bpp) return fail(`${where}: encoding ${m.encoding} not displayable`);
    if (!(m.width > 0 && m.height > 0)) fail(`${where}: size ${m.width} x ${m.height}`);
    if (m.step < m.width * bpp) fail(`${where}: step ${m.step} < width * ${bpp}`);
    if (m.data.length !== m.step * m.height) fail(`${where}: ${m.data.length} bytes, expected step * height = ${m.step * m.height}`);
  },
  "foxglove.CameraCalibration": (m, where) => {
    timestampOk(m.timestamp, where);
    if (!m.frame_id) fail(`${where}: empty frame_id`);
    if (m.K.length !== 9) fail(`${where}: K has ${m.K.length} values`);
    if (m.R.length !== 9) fail(`${where}: R has ${m.R.length} values`);
    if (m.P.length !== 12) fail(`${where}: P has ${m.P.length} values`);
    if (!(m.K[0] > 0 && m.K[4] > 0)) fail(`${where}: focal lengths ${m.K[0]}, ${m.K[4]}`);
  },
  "foxglove.PoseInFrame": (m, where) => {
    timestampOk(m.timestamp, where);
    if (!m.frame_id) fail(`${where}: empty frame_id`);
    unitQuaternion(m.pose?.orientation, where);
  },
  "foxglove.FrameTransform": (m, where) => {
    timestampOk(m.timestamp, where);
    if (!m.parent_frame_id || !m.child_frame_id) fail(`${where}: empty frame id`);
    unitQuaternion(m.rotation, where);
  },
  "foxglove.SceneUpdate": (m, where) => {
    if (m.entities.length === 0 && m.deletions.length === 0) fail(`${where}: empty update`);
    for (const [i, e] of m.entities.entries()) {
      const w = `${where}.entities[${i}]`;
      timestampOk(e.timestamp, w);
      if (!e.id || !e.frame_id) fail(`${w}: empty id or frame_id`);
      for (const l of e.lines) {
        if (l.points.length < 2) fail(`${w}: line with ${l.points.length} points`);
        if (!(l.thickness > 0)) fail(`${w}: line thickness ${l.thickness}`);
        colorOk(l.color, w);
      }
      for (const c of e.cubes) {
        if (!(c.size?.x > 0 && c.size?.y > 0 && c.size?.z > 0)) fail(`${w}: cube size ${JSON.stringify(c.size)}`);
        unitQuaternion(c.pose?.orientation, w);
        colorOk(c.color, w);
      }
      for (const t of e.texts) {
        if (!t.text) fail(`${w}: empty text`);
      }
    }
  },
};

// The channels a semexp log has on Foxglove schemas (log/topics.hpp).
const expected = {
  "/camera/rgb": "foxglove.RawImage",
  "/camera/depth": "foxglove.RawImage",
  "/camera/calibration": "foxglove.CameraCalibration",
  "/mav/pose": "foxglove.PoseInFrame",
  "/tf": "foxglove.FrameTransform",
  "/planner/path": "foxglove.SceneUpdate",
  "/objects/boxes": "foxglove.SceneUpdate",
};

// --- Main ---------------------------------------------------------------------------------------
const bytes = await readFile(file);
const readable = {
  size: async () => BigInt(bytes.length),
  read: async (offset, length) => {
    const start = Number(offset);
    return new Uint8Array(bytes.buffer, bytes.byteOffset + start, Number(length));
  },
};
const decompressHandlers = await mcapSupport.loadDecompressHandlers();
const reader = await mcapCore.McapIndexedReader.Initialize({ readable, decompressHandlers });
if (!reader.header.profile.startsWith("semexp/")) fail(`profile ${reader.header.profile}`);

const ref = referenceRoot();
const byTopic = new Map();
for (const channel of reader.channelsById.values()) byTopic.set(channel.topic, channel);

for (const [topic, schemaName] of Object.entries(expected)) {
  const channel = byTopic.get(topic);
  if (!channel) {
    fail(`${topic}: no such channel`);
    continue;
  }
  const schema = reader.schemasById.get(channel.schemaId);
  if (!schema || schema.name !== schemaName) {
    fail(`${topic}: schema ${schema?.name}, expected ${schemaName}`);
    continue;
  }
  if (schema.encoding !== "protobuf" || channel.messageEncoding !== "protobuf") {
    fail(`${topic}: encodings ${schema.encoding} / ${channel.messageEncoding}`);
    continue;
  }
}

const compared = new Set();
const samples = new Map();  // topic -> count checked
for (const channel of reader.channelsById.values()) {
  const schema = reader.schemasById.get(channel.schemaId);
  if (!schema || !schema.name.startsWith("foxglove.")) continue;
  let ours;
  try {
    ours = mcapSupport.protobufFromBinaryDescriptor(schema.data);
    ours.resolveAll();
  } catch (e) {
    fail(`${channel.topic}: the log's FileDescriptorSet does not load: ${e.message}`);
    continue;
  }
  const refType = ref.lookupType(schema.name);
  if (!compared.has(schema.name)) {
    const before = failures;
    compareTypes(ours.lookupType(schema.name), refType, schema.name, new Set());
    if (failures === before) pass(`${schema.name}: field names, numbers and types match @foxglove/schemas`);
    compared.add(schema.name);
  }
  samples.set(channel.topic, { channel, ourType: ours.lookupType(schema.name), refType, n: 0 });
}

const kSamplesPerTopic = 3;
for await (const message of reader.readMessages()) {
  const channel = reader.channelsById.get(message.channelId);
  const s = samples.get(channel.topic);
  if (!s || s.n >= kSamplesPerTopic) continue;
  const where = `${channel.topic}@${message.logTime}`;
  let decoded;
  try {
    decoded = s.refType.decode(message.data);
  } catch (e) {
    fail(`${where}: does not decode as the reference ${s.refType.fullName}: ${e.message}`);
    continue;
  }
  const asObject = (type, m) => JSON.stringify(type.toObject(m, { longs: String, bytes: String, defaults: true, enums: String }));
  const mine = s.ourType.decode(message.data);
  if (asObject(s.refType, decoded) !== asObject(s.ourType, mine)) {
    fail(`${where}: decodes differently with the log's schema and the reference`);
  }
  const check = checks[s.refType.fullName.replace(/^\./, "")];
  if (check) check(s.refType.toObject(decoded, { defaults: true, longs: Number, enums: String }), where);
  s.n++;
}
for (const [topic, s] of samples) {
  if (s.n === 0) fail(`${topic}: no messages`);
  else pass(`${topic}: ${s.n} sample messages decode with the reference schema and pass the checks`);
}
for (const topic of Object.keys(expected)) {
  if (!samples.has(topic)) fail(`${topic}: not checked`);
}

if (failures > 0) {
  console.log(`${failures} failure(s)`);
  process.exit(1);
}
console.log("all Foxglove channels valid");
