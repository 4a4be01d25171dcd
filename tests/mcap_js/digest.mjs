// Per-topic digests of an MCAP file, read with the official TypeScript reader (@mcap/core):
//
//   node digest.mjs FILE.mcap [IGNORED_TOPIC ...]
//
// Prints one line per channel, sorted by topic: topic, schema name, message count and the
// SHA-256 over every message's log time, publish time and serialized bytes in file order. Two
// recordings whose lines agree hold the same messages bit for bit, whatever their metadata (the
// descriptor as run) and chunking. scripts/same_outputs.sh uses it.
import { open } from "node:fs/promises";
import { createHash } from "node:crypto";
import { createRequire } from "node:module";

const require = createRequire(import.meta.url);
const { McapIndexedReader } = require("@mcap/core");
const { FileHandleReadable } = require("@mcap/nodejs");
const { decompress } = require("fzstd");

const [file, ...ignored] = process.argv.slice(2);
if (!file) {
  console.error("usage: node digest.mjs FILE.mcap [IGNORED_TOPIC ...]");
  process.exit(2);
}
const handle = await open(file, "r");
const reader = await McapIndexedReader.Initialize({
  readable: new FileHandleReadable(handle),
  decompressHandlers: { zstd: (buf, size) => decompress(buf, new Uint8Array(Number(size))) },
});
const perChannel = new Map();
for (const [id, ch] of reader.channelsById) {
  if (ignored.includes(ch.topic)) continue;
  const schema = reader.schemasById.get(ch.schemaId);
  perChannel.set(id, { topic: ch.topic, schema: schema ? schema.name : "", count: 0, hash: createHash("sha256") });
}
for await (const m of reader.readMessages()) {
  const c = perChannel.get(m.channelId);
  if (!c) continue;
  const stamp = Buffer.alloc(16);
  stamp.writeBigUInt64LE(m.logTime, 0);
  stamp.writeBigUInt64LE(m.publishTime, 8);
  c.hash.update(stamp);
  c.hash.update(m.data);
  c.count += 1;
}
await handle.close();
const lines = [...perChannel.values()]
  .map((c) => `${c.topic} ${c.schema} ${c.count} ${c.hash.digest("hex")}`)
  .sort();
for (const l of lines) console.log(l);
