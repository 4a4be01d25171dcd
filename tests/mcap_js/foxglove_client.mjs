// An independent client of the project's Foxglove live view (ocp.io.Foxglove): the
// @foxglove/ws-protocol client on the `ws` WebSocket connects to a running deployment, lists
// the advertised channels with their schemas, subscribes to the topics named on the command
// line and decodes each message with @foxglove/omgidl-serialization from the advertised OMG
// IDL schema, as Foxglove Studio does.
//   node foxglove_client.mjs ws://127.0.0.1:PORT COUNT TOPIC...
// Prints one JSON line per advertised channel ({"channel": ...}) and per decoded message
// ({"topic", "timestamp", "stamp_ns", "fields"}), then {"done": true}; exit 1 on any failure
// (no server within 20 s, a topic not advertised, a message that does not decode).
import { createRequire } from "node:module";

const require = createRequire(import.meta.url);
const { FoxgloveClient } = require("@foxglove/ws-protocol");
const WebSocket = require("ws");
const { parseIDL } = require("@foxglove/omgidl-parser");
const { MessageReader } = require("@foxglove/omgidl-serialization");

const [url, countArg, ...topics] = process.argv.slice(2);
const count = Number(countArg);
const fail = (msg) => {
  console.error(`foxglove_client: ${msg}`);
  process.exit(1);
};
const deadline = Date.now() + 20000;

function connect() {
  const client = new FoxgloveClient({ ws: new WebSocket(url, [FoxgloveClient.SUPPORTED_SUBPROTOCOL]) });
  const readers = new Map(); // subscription id -> {topic, reader}
  const got = new Map(topics.map((t) => [t, 0]));
  client.on("error", () => {
    if (readers.size > 0) fail("connection error after subscribing");
    if (Date.now() > deadline) fail(`no server at ${url}`);
    setTimeout(connect, 200);  // the deployment is still starting
  });
  client.on("advertise", (channels) => {
    for (const c of channels)
      console.log(JSON.stringify({ channel: { id: c.id, topic: c.topic, encoding: c.encoding, schemaName: c.schemaName, schemaEncoding: c.schemaEncoding, schemaBytes: c.schema.length } }));
    for (const t of topics) {
      const c = channels.find((ch) => ch.topic === t);
      if (!c) fail(`${t} is not advertised`);
      if (c.encoding !== "cdr" || c.schemaEncoding !== "omgidl") fail(`${t}: encoding ${c.encoding}, schema ${c.schemaEncoding}`);
      const reader = new MessageReader(c.schemaName, parseIDL(c.schema));
      readers.set(client.subscribe(c.id), { topic: t, reader });
    }
  });
  client.on("message", ({ subscriptionId, timestamp, data }) => {
    const r = readers.get(subscriptionId);
    if (!r || got.get(r.topic) >= count) return;
    let m;
    try {
      m = r.reader.readMessage(new Uint8Array(data.buffer, data.byteOffset, data.byteLength));
    } catch (e) {
      fail(`${r.topic}: ${e.message}`);
    }
    const fields = {};
    for (const [k, v] of Object.entries(m)) if (typeof v === "number") fields[k] = v;
    console.log(JSON.stringify({ topic: r.topic, timestamp: timestamp.toString(), stamp_ns: m.header.stamp_ns.toString(), fields }));
    got.set(r.topic, got.get(r.topic) + 1);
    if ([...got.values()].every((n) => n >= count)) {
      console.log(JSON.stringify({ done: true }));
      client.close();
      process.exit(0);
    }
  });
}
setTimeout(() => fail("timed out before every topic had its messages"), 60000);
connect();
