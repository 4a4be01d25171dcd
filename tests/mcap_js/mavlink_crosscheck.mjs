// The MAVLink codec (components/mavlink) against an independent implementation, node-mavlink
// (its message tables from mavlink-mappings, pinned by package-lock.json).
//
//   node mavlink_crosscheck.mjs INPUT.json > NODE_FRAMES.txt
//
// INPUT (written by the C++ test): {"crc_extra": {id: value}, "key": hex, "frames": [{"hex",
// "id", "values": {snake_name: [decimal strings]}}]}. Checks that every CRC_EXTRA equals
// node-mavlink's magic number, and that node-mavlink's splitter and parser accept every frame
// (no CRC error, no unknown message), decode the same values and verify the signed frames with
// the key. Prints frames node-mavlink serialises (v2, unsigned and signed) with their values, one
// per line ("FRAME hex id signed name=v,v ..."), for the C++ test to decode. Exit 0 when every check passes, 1 otherwise (the reasons on stderr).
import { readFileSync } from 'node:fs';
import { PassThrough } from 'node:stream';
import {
  MSG_ID_MAGIC_NUMBER, MavLinkPacketSplitter, MavLinkPacketParser, MavLinkProtocolV2, minimal, common,
} from 'node-mavlink';

const input = JSON.parse(readFileSync(process.argv[2], 'utf8'));
const key = Buffer.from(input.key, 'hex');
const registry = { ...minimal.REGISTRY, ...common.REGISTRY };
const problems = [];

// A field's property name in node-mavlink's classes, from its definition name (FIELDS' source).
const property = (clazz, source) => clazz.FIELDS.find((f) => f.source === source)?.name;
const build = (clazz, values) => {
  const m = new clazz();
  for (const f of clazz.FIELDS) m[f.name] = f.length > 0 ? Array(f.length).fill(0) : (f.type.startsWith('uint64') || f.type.startsWith('int64') ? 0n : 0);
  for (const [source, v] of Object.entries(values)) m[property(clazz, source)] = v;
  return m;
};

for (const [id, value] of Object.entries(input.crc_extra)) {
  if (MSG_ID_MAGIC_NUMBER[id] !== value) problems.push(`CRC_EXTRA of message ${id}: ours ${value}, node-mavlink ${MSG_ID_MAGIC_NUMBER[id]}`);
}

// Our frames through node-mavlink's stream parser, all in one buffer (merged datagrams).
const source = new PassThrough();
const splitter = new MavLinkPacketSplitter({}, { onCrcError: () => problems.push('node-mavlink: a CRC error') });
const parser = new MavLinkPacketParser();
source.pipe(splitter).pipe(parser);
const packets = [];
parser.on('data', (p) => packets.push(p));
const done = new Promise((resolve) => parser.on('end', resolve));
source.end(Buffer.concat(input.frames.map((f) => Buffer.from(f.hex, 'hex'))));
await done;

if (packets.length !== input.frames.length) problems.push(`node-mavlink parsed ${packets.length} of ${input.frames.length} frames`);
if (splitter.invalidPackages !== 0 || splitter.unknownPackagesCount !== 0) {
  problems.push(`node-mavlink: ${splitter.invalidPackages} invalid, ${splitter.unknownPackagesCount} unknown packages`);
}
let signedVerified = 0;
packets.forEach((packet, i) => {
  const f = input.frames[i];
  if (!f) return;
  if (packet.header.msgid !== f.id) {
    problems.push(`frame ${i}: message ${packet.header.msgid}, expected ${f.id}`);
    return;
  }
  const clazz = registry[f.id];
  const data = packet.protocol.data(packet.payload, clazz);
  for (const [name, expected] of Object.entries(f.values)) {
    const prop = property(clazz, name);
    const got = prop === undefined ? undefined : data[prop];
    if (got === undefined) {
      problems.push(`frame ${i} (${clazz.MSG_NAME}): node-mavlink has no field ${name}`);
      continue;
    }
    const list = Array.isArray(got) ? got : [got];
    expected.forEach((e, k) => {
      const g = list[k];
      const same = typeof g === 'bigint' ? g === BigInt(e) : (typeof g === 'string' ? g.charCodeAt(0) === Number(e) : Number(e) === g);
      if (!same) problems.push(`frame ${i} (${clazz.MSG_NAME}).${name}[${k}]: ours ${e}, node-mavlink ${g}`);
    });
  }
  if (packet.signature) {
    if (!packet.signature.matches(key)) problems.push(`frame ${i}: node-mavlink does not verify our signature`);
    else ++signedVerified;
  }
});
if (signedVerified !== input.frames.filter((f) => f.signed).length) problems.push(`node-mavlink verified ${signedVerified} signatures`);

// node-mavlink's own frames for us to decode: serialised by MavLinkProtocolV2, and signed the way
// node-mavlink signs (a protocol with the signed incompat flag, then sign()).
const out = [];
const plainProtocol = new MavLinkProtocolV2(7, 42);
const signedProtocol = new MavLinkProtocolV2(7, 42, MavLinkProtocolV2.IFLAG_SIGNED);
const samples = [
  [minimal.Heartbeat, { type: 1, autopilot: 12, base_mode: 81, custom_mode: 65536 * 3 + 4, system_status: 4, mavlink_version: 3 }],
  [common.CommandLong, { target_system: 1, target_component: 1, command: 176, param1: 1, param2: 4, param7: -2.5 }],
  [common.SetPositionTargetLocalNed, { time_boot_ms: 123456, target_system: 1, target_component: 1, coordinate_frame: 1, type_mask: 3576,
                                       x: 100.5, y: -20.25, z: -100, yaw: 0.5 }],
  [common.HilActuatorControls, { time_usec: 1234567890123n, controls: [0.25, 0.5, 0.75, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.125], mode: 129, flags: 1n }],
];
samples.forEach(([clazz, values], i) => {
  const m = build(clazz, values);
  const text = Object.fromEntries(Object.entries(values).map(([k, v]) => [k, (Array.isArray(v) ? v : [v]).map(String)]));
  out.push({ hex: plainProtocol.serialize(m, i).toString('hex'), id: clazz.MSG_ID, values: text, signed: false });
  const signed = signedProtocol.sign(signedProtocol.serialize(m, i), 3, key, 1700000000000 + i);
  out.push({ hex: signed.toString('hex'), id: clazz.MSG_ID, values: text, signed: true });
});
for (const f of out) {
  const fields = Object.entries(f.values).map(([n, v]) => `${n}=${v.join(',')}`).join(' ');
  process.stdout.write(`FRAME ${f.hex} ${f.id} ${f.signed ? 1 : 0} ${fields}\n`);
}

if (problems.length > 0) {
  for (const p of problems) process.stderr.write(p + '\n');
  process.exit(1);
}
process.stderr.write(`mavlink_crosscheck: ${Object.keys(input.crc_extra).length} CRC_EXTRA values, ${packets.length} frames (${signedVerified} signed) agree\n`);
