// Quick analysis of a pursuit recording: closest approaches (horizontal) of the UAV to the
// target's truth, and the tracker's error and 1-sigma there.   node passes.mjs FILE.mcap
import { open } from "node:fs/promises";
import { createRequire } from "node:module";
const require = createRequire(import.meta.url);
const { McapIndexedReader } = require("@mcap/core");
const { FileHandleReadable } = require("@mcap/nodejs");
const { parseIDL } = require("@foxglove/omgidl-parser");
const { MessageReader } = require("@foxglove/omgidl-serialization");
const { decompress } = require("fzstd");
const h = await open(process.argv[2], "r");
const r = await McapIndexedReader.Initialize({ readable: new FileHandleReadable(h),
  decompressHandlers: { zstd: (b, n) => decompress(b, new Uint8Array(Number(n))) } });
const readers = new Map();
for (const [id, ch] of r.channelsById) {
  const s = r.schemasById.get(ch.schemaId);
  readers.set(id, new MessageReader(s.name, parseIDL(new TextDecoder().decode(s.data))));
}
const uav = new Map(), tgt = new Map(), trk = [];
for await (const m of r.readMessages()) {
  const ch = r.channelsById.get(m.channelId);
  const v = readers.get(m.channelId).readMessage(m.data);
  const t = Number(m.logTime) / 1e9;
  if (ch.topic === "/sim/state") uav.set(Math.round(t * 100), [v.x_m, v.y_m]);
  if (ch.topic === "/target/truth") tgt.set(Math.round(t * 100), [v.position_m[0], v.position_m[1]]);
  if (ch.topic === "/tracker/target") trk.push([t, v.position_m[0], v.position_m[1], Array.from(v.sqrt_covariance)]);
}
const d = [];
for (const [k, p] of tgt) { const u = uav.get(k); if (u) d.push([k / 100, Math.hypot(u[0] - p[0], u[1] - p[1])]); }
d.sort((a, b) => a[0] - b[0]);
for (let i = 1; i + 1 < d.length; ++i) {
  if (d[i][1] <= d[i - 1][1] && d[i][1] < d[i + 1][1] && d[i][1] < 150) {
    const tk = trk.reduce((b, x) => Math.abs(x[0] - d[i][0]) < Math.abs(b[0] - d[i][0]) ? x : b, trk[0]);
    const p = tgt.get(Math.round(d[i][0] * 100));
    const L = tk[3];  // packed lower 4x4: L00, L10, L11, L20, L21, L22, ...
    const s = Math.sqrt((L[0] ** 2 + L[1] ** 2 + L[2] ** 2) / 2);
    console.log(`t ${d[i][0].toFixed(2)} s: closest ${d[i][1].toFixed(2)} m; tracker error ${Math.hypot(tk[1] - p[0], tk[2] - p[1]).toFixed(2)} m, 1 sigma ${s.toFixed(2)} m`);
  }
}
await h.close();
