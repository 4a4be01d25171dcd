// An autopilot stand-in built on node-mavlink, for the bridge's interop test: over UDP loopback
// it sends a PX4 fixed wing's HEARTBEAT (1 Hz), ATTITUDE and LOCAL_POSITION_NED (50 Hz), takes
// the payload's SET_POSITION_TARGET_LOCAL_NED and HEARTBEAT, and enters offboard (custom mode
// 6 << 16) when asked by COMMAND_LONG MAV_CMD_DO_SET_MODE, as PX4 does once setpoints stream.
//
//   node mavlink_vehicle.mjs VEHICLE_PORT BRIDGE_PORT SECONDS
//
// Prints READY once it listens, and one line at the end: VEHICLE setpoints=... heartbeats=... mode_requests=...
// first_setpoint_at=... offboard_at=... (s on its clock) last=x,y,z invalid=... unknown=...
import dgram from 'node:dgram';
import { PassThrough } from 'node:stream';
import { MavLinkPacketSplitter, MavLinkPacketParser, MavLinkProtocolV2, minimal, common } from 'node-mavlink';

const [vehiclePort, bridgePort, seconds] = process.argv.slice(2).map(Number);
const socket = dgram.createSocket('udp4');
const protocol = new MavLinkProtocolV2(1, 1);
const registry = { ...minimal.REGISTRY, ...common.REGISTRY };
const input = new PassThrough();
const splitter = new MavLinkPacketSplitter();
const parser = new MavLinkPacketParser();
input.pipe(splitter).pipe(parser);

const t0 = Date.now();
let seq = 0, setpoints = 0, heartbeats = 0, modeRequests = 0, customMode = 0, offboardAt = -1;
let last = [NaN, NaN, NaN];
let firstSetpointAt = -1;
const send = (m) => socket.send(protocol.serialize(m, seq++ & 255), bridgePort, '127.0.0.1');

parser.on('data', (packet) => {
  const clazz = registry[packet.header.msgid];
  if (!clazz) return;
  const data = packet.protocol.data(packet.payload, clazz);
  if (clazz === common.SetPositionTargetLocalNed) {
    ++setpoints;
    if (firstSetpointAt < 0) firstSetpointAt = (Date.now() - t0) / 1000;
    last = [data.x, data.y, data.z];
  } else if (clazz === minimal.Heartbeat) {
    ++heartbeats;
  } else if (clazz === common.CommandLong && data.command === 176) {
    ++modeRequests;
    customMode = (data._param2 ?? data.param2) << 16;
    if (offboardAt < 0) offboardAt = (Date.now() - t0) / 1000;
    const ack = new common.CommandAck();
    ack.command = 176; ack.result = 0;
    send(ack);
  }
});
socket.on('message', (buffer) => input.write(buffer));
socket.on('listening', () => process.stdout.write('READY\n'));
socket.bind(vehiclePort, '127.0.0.1');

const telemetry = setInterval(() => {
  const t = (Date.now() - t0) / 1000;
  const att = new common.Attitude();
  att.timeBootMs = Math.round(1000 * t); att.roll = 0.1; att.pitch = 0.05; att.yaw = 1.0;
  att.rollspeed = 0; att.pitchspeed = 0; att.yawspeed = 0.02;
  send(att);
  const pos = new common.LocalPositionNed();
  pos.timeBootMs = Math.round(1000 * t); pos.x = 10 + 25 * t; pos.y = -5; pos.z = -100; pos.vx = 25; pos.vy = 0; pos.vz = 0;
  send(pos);
}, 20);
const beat = () => {
  const hb = new minimal.Heartbeat();
  hb.type = 1; hb.autopilot = 12; hb.baseMode = 1; hb.customMode = customMode; hb.systemStatus = 4; hb.mavlinkVersion = 3;
  send(hb);
};
beat();
const heartbeat = setInterval(beat, 1000);

setTimeout(() => {
  clearInterval(telemetry);
  clearInterval(heartbeat);
  socket.close();
  process.stdout.write(`VEHICLE setpoints=${setpoints} heartbeats=${heartbeats} mode_requests=${modeRequests} first_setpoint_at=${firstSetpointAt} offboard_at=${offboardAt} ` +
    `last=${last.join(',')} invalid=${splitter.invalidPackages} unknown=${splitter.unknownPackagesCount}\n`);
  process.exit(0);
}, 1000 * seconds);
