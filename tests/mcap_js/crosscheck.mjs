// Cross-check of the project's MCAP writer against the official TypeScript implementation.
//
//   node crosscheck.mjs FILE.mcap EXPECTED.json
//
// Opens FILE with @mcap/core's McapIndexedReader (through @mcap/nodejs's file-handle readable,
// zstd chunks through fzstd), reads every message with CRC checks on, decodes each with
// @foxglove/omgidl-serialization's MessageReader built from the channel's schema (the IDL text,
// parsed by @foxglove/omgidl-parser) and compares every field with EXPECTED, which the C++ test
// writes from the C++ reader and idl_cdr decoder:
//   {"messages": [{"topic", "sequence", "log_time", "publish_time", "schema", "value"}, ...]}
// with every scalar as text. Then it seeks (a time window on some topics) and checks that the
// official reader returns exactly the expected subset. Prints one JSON line; exit 0 = all equal.
import { readFileSync } from "node:fs";
import { open } from "node:fs/promises";
import { createRequire } from "node:module";

const require = createRequire(import.meta.url);
const { McapIndexedReader } = require("@mcap/core");
const { FileHandleReadable } = require("@mcap/nodejs");
const { parseIDL } = require("@foxglove/omgidl-parser");
const { MessageReader } = require("@foxglove/omgidl-serialization");
const { decompress } = require("fzstd");

const [file, expectedPath] = process.argv.slice(2);
if (!file || !expectedPath) {
  console.error("usage: node crosscheck.mjs FILE.mcap EXPECTED.json");
  process.exit(2);
}

const problems = [];
const problem = (what) => {
  if (problems.length < 20) problems.push(what);
};

/** Compares a decoded value with the C++ text form; scalars by the type JS decoded. */
function compare(expected, actual, path) {
  if (Array.isArray(expected)) {
    const list = ArrayBuffer.isView(actual) ? Array.from(actual) : actual;
    if (!Array.isArray(list)) return problem(`${path}: expected a list, found ${typeof actual}`);
    if (list.length !== expected.length)
      return problem(`${path}: expected ${expected.length} items, found ${list.length}`);
    expected.forEach((e, i) => compare(e, list[i], `${path}[${i}]`));
    return;
  }
  if (typeof expected === "object" && expected !== null) {
    if (typeof actual !== "object" || actual === null) return problem(`${path}: expected a struct, found ${actual}`);
    const ek = Object.keys(expected);
    const ak = Object.keys(actual);
    if (ek.join(",") !== ak.join(",")) return problem(`${path}: fields [${ek}] vs [${ak}]`);
    for (const k of ek) compare(expected[k], actual[k], `${path}.${k}`);
    return;
  }
  let same;
  switch (typeof actual) {
    case "bigint":
      same = BigInt(expected) === actual;
      break;
    case "number":
      same = Number(expected) === actual || Math.fround(Number(expected)) === actual;
      break;
    case "boolean":
      same = expected === String(actual);
      break;
    case "string":
      same = expected === actual;
      break;
    default:
      same = false;
  }
  if (!same) problem(`${path}: C++ decoded ${JSON.stringify(expected)}, JS decoded ${String(actual)} (${typeof actual})`);
}

const expected = JSON.parse(readFileSync(expectedPath, "utf8")).messages;
const expectedByKey = new Map(expected.map((m) => [`${m.topic}#${m.sequence}`, m]));

const handle = await open(file, "r");
try {
  const reader = await McapIndexedReader.Initialize({
    readable: new FileHandleReadable(handle),
    decompressHandlers: {
      zstd: (data, size) => decompress(data, new Uint8Array(Number(size))),
    },
  });

  const readers = new Map(); // schema id -> MessageReader
  const textDecoder = new TextDecoder();
  for (const channel of reader.channelsById.values()) {
    const schema = reader.schemasById.get(channel.schemaId);
    if (!schema) {
      problem(`channel ${channel.topic}: schema ${channel.schemaId} is not in the summary`);
      continue;
    }
    if (schema.encoding !== "omgidl") problem(`schema ${schema.name}: encoding ${schema.encoding}, expected omgidl`);
    if (channel.messageEncoding !== "cdr") problem(`channel ${channel.topic}: encoding ${channel.messageEncoding}`);
    if (!readers.has(schema.id)) {
      readers.set(schema.id, new MessageReader(schema.name, parseIDL(textDecoder.decode(schema.data))));
    }
  }

  let count = 0;
  let lastTime = -1n;
  const seen = new Set();
  for await (const msg of reader.readMessages({ validateCrcs: true })) {
    const channel = reader.channelsById.get(msg.channelId);
    const key = `${channel.topic}#${msg.sequence}`;
    const exp = expectedByKey.get(key);
    count++;
    if (msg.logTime < lastTime) problem(`${key}: log time ${msg.logTime} after ${lastTime}`);
    lastTime = msg.logTime;
    if (!exp) {
      problem(`${key}: not expected`);
      continue;
    }
    seen.add(key);
    if (String(msg.logTime) !== exp.log_time) problem(`${key}: log time ${msg.logTime}, expected ${exp.log_time}`);
    if (String(msg.publishTime) !== exp.publish_time) problem(`${key}: publish time ${msg.publishTime}`);
    const schema = reader.schemasById.get(channel.schemaId);
    if (schema.name !== exp.schema) problem(`${key}: schema ${schema.name}, expected ${exp.schema}`);
    let value;
    try {
      value = readers.get(channel.schemaId).readMessage(msg.data);
    } catch (err) {
      problem(`${key}: omgidl-serialization cannot decode it: ${err.message}`);
      continue;
    }
    compare(exp.value, value, key);
  }
  if (count !== expected.length) problem(`read ${count} messages, expected ${expected.length}`);
  if (reader.statistics && reader.statistics.messageCount !== BigInt(expected.length))
    problem(`Statistics.messageCount ${reader.statistics.messageCount}, expected ${expected.length}`);

  // A seek: the middle third of the time range, on every other topic.
  const times = expected.map((m) => BigInt(m.log_time));
  const t0 = times.reduce((a, b) => (a < b ? a : b));
  const t1 = times.reduce((a, b) => (a > b ? a : b));
  const startTime = t0 + (t1 - t0) / 3n;
  const endTime = t0 + (2n * (t1 - t0)) / 3n;
  const topics = [...new Set(expected.map((m) => m.topic))].sort().filter((_, i) => i % 2 === 0);
  const want = expected
    .filter((m) => topics.includes(m.topic) && BigInt(m.log_time) >= startTime && BigInt(m.log_time) <= endTime)
    .map((m) => `${m.topic}#${m.sequence}`);
  const got = [];
  for await (const msg of reader.readMessages({ topics, startTime, endTime })) {
    got.push(`${reader.channelsById.get(msg.channelId).topic}#${msg.sequence}`);
  }
  if (got.join(" ") !== want.join(" ")) problem(`seek: got ${got.length} messages, expected ${want.length}`);

  const compression = [...new Set(reader.chunkIndexes.map((c) => c.compression || "none"))];
  const metadata = reader.metadataIndexes.map((m) => m.name);
  const ok = problems.length === 0;
  console.log(
    JSON.stringify({
      ok,
      messages: count,
      chunks: reader.chunkIndexes.length,
      compression,
      channels: reader.channelsById.size,
      schemas: reader.schemasById.size,
      metadata,
      seek: { topics: topics.length, messages: got.length },
      library: reader.header.library,
      problems,
    }),
  );
  process.exitCode = ok ? 0 : 1;
} finally {
  await handle.close();
}
