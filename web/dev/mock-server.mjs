#!/usr/bin/env node
// Development tool only: a stand-in for `geeros serve` so that the cockpit and its
// end-to-end script can be worked on without the Python package.
//
// It serves the built cockpit (src/geeros/server/static/) at `/` and speaks the /twin
// channel, version 1 (docs/protocol.md), with a crude fake robot: NOT the physics of
// the twin (speed and yaw rate follow their set-points through first-order lags, the
// tilt is the lean an acceleration needs plus a damped oscillation excited by pushes).
//
//   node dev/mock-server.mjs [--port 8765] [--host 127.0.0.1] [--static DIR]
//
// Prints `mock-server listening on http://HOST:PORT/` once ready (port 0 = any free port).

import { createReadStream, existsSync, statSync } from 'node:fs';
import { createServer } from 'node:http';
import { extname, join, normalize, resolve, sep } from 'node:path';
import { fileURLToPath } from 'node:url';
import { WebSocketServer } from 'ws';

const args = process.argv.slice(2);
function option(name, fallback) {
  const i = args.indexOf(name);
  return i >= 0 && i + 1 < args.length ? args[i + 1] : fallback;
}
const host = option('--host', '127.0.0.1');
const port = Number(option('--port', '8765'));
const staticDir = resolve(
  option('--static', fileURLToPath(new URL('../../src/geeros/server/static/', import.meta.url))),
);

const TYPES = {
  '.html': 'text/html; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.css': 'text/css; charset=utf-8',
  '.svg': 'image/svg+xml',
  '.png': 'image/png',
  '.json': 'application/json',
  '.ico': 'image/x-icon',
};

const server = createServer((req, res) => {
  const url = new URL(req.url ?? '/', 'http://localhost');
  let rel = decodeURIComponent(url.pathname);
  if (rel.endsWith('/')) rel += 'index.html';
  const file = normalize(join(staticDir, rel));
  if (!file.startsWith(staticDir + sep) || !existsSync(file) || !statSync(file).isFile()) {
    res.writeHead(404, { 'content-type': 'text/plain' });
    res.end(existsSync(join(staticDir, 'index.html')) ? 'not found' : 'cockpit not built: run npm run build');
    return;
  }
  res.writeHead(200, { 'content-type': TYPES[extname(file)] ?? 'application/octet-stream' });
  createReadStream(file).pipe(res);
});

// ---------------------------------------------------------------- the fake robot

const DT = 0.01; // s, control period as on the robot
const G = 9.81;
const GAIN_NAMES = ['Kp2', 'Ki2', 'Kpxi2', 'Kixi2'];

function initialRobot() {
  return {
    t: 0, x_m: 0, y_m: 0, psi: 0, theta_m: 0, theta: 0, v_m: 0, omega: 0, xi: 0, theta_est: 0,
    vref: 0, xiref: 0, V_RD: 0, V_RG: 0,
    running: false, fallen: false, paused: false, replaying: false, recording: false,
    missed: 0, ticks: 0,
    gains: { Kp2: 1, Ki2: 1, Kpxi2: 1, Kixi2: 1 },
    controller: 'stock', preset: 'document', program: 'geeros', values: {},
    // hidden
    osc: 0, oscRate: 0, lastDriveAt: -Infinity, pushUntil: 0, pushSign: 0,
  };
}
let robot = initialRobot();

function step() {
  const r = robot;
  if (r.paused) return;
  r.t += DT;
  if (Date.now() - r.lastDriveAt > 2000) {
    r.vref = 0;
    r.xiref = 0;
  }
  if (r.running && !r.fallen) {
    r.ticks += 1;
    const tau = 0.5 / Math.max(0.2, r.gains.Ki2);
    const accel = (r.vref - r.v_m) / tau;
    r.v_m += accel * DT;
    r.xi += ((r.xiref - r.xi) / 0.3) * DT;
    // Damped tilt oscillation (about 1.3 Hz, damping ratio 0.35), excited by pushes.
    const w = 8;
    const push = r.t < r.pushUntil ? r.pushSign * 40 : 0;
    r.oscRate += (-2 * 0.35 * w * r.oscRate - w * w * r.osc + push) * DT;
    r.osc += r.oscRate * DT;
    const lean = Math.atan(accel / G);
    const theta = lean + r.osc;
    r.omega = (theta - r.theta) / DT;
    r.theta = theta;
    r.theta_est += (r.theta - r.theta_est) * 0.2;
    r.V_RD = Math.max(-6, Math.min(6, 8 * accel + 25 * r.theta - 0.5 * (r.xiref - r.xi)));
    r.V_RG = Math.max(-6, Math.min(6, 8 * accel + 25 * r.theta + 0.5 * (r.xiref - r.xi)));
    if (Math.abs(r.theta) > 0.6) {
      r.fallen = true;
      r.running = false;
      broadcast({ v: 1, type: 'event', name: 'fall', t: r.t });
    }
  } else {
    r.v_m *= 0.9;
    r.xi *= 0.9;
    r.V_RD = 0;
    r.V_RG = 0;
  }
  r.psi += r.xi * DT;
  r.x_m += r.v_m * Math.cos(r.psi) * DT;
  r.y_m += r.v_m * Math.sin(r.psi) * DT;
  r.theta_m += (r.v_m / 0.045) * DT;
}

function publicState() {
  const { osc, oscRate, lastDriveAt, pushUntil, pushSign, ...visible } = robot;
  return { v: 1, type: 'state', ...visible, gains: { ...robot.gains } };
}

// ---------------------------------------------------------------- the /twin channel

const wss = new WebSocketServer({ noServer: true, maxPayload: 64 * 1024 });
server.on('upgrade', (req, socket, head) => {
  if (new URL(req.url ?? '/', 'http://localhost').pathname !== '/twin') {
    socket.destroy();
    return;
  }
  wss.handleUpgrade(req, socket, head, (ws) => wss.emit('connection', ws, req));
});

function broadcast(message) {
  const text = JSON.stringify(message);
  for (const client of wss.clients) if (client.readyState === 1) client.send(text);
}

const finite = (x) => typeof x === 'number' && Number.isFinite(x);

function handle(ws, text) {
  const reply = (m) => ws.send(JSON.stringify({ v: 1, ...m }));
  const refuse = (message, request) => reply({ type: 'error', message, ...(request ? { request } : {}) });
  let m;
  try {
    m = JSON.parse(text);
  } catch {
    return refuse('not JSON');
  }
  if (typeof m !== 'object' || m === null || m.v !== 1) return refuse('expected an object with "v": 1');
  const ack = (detail) => reply({ type: 'ack', request: m.type, ...(detail ? { detail } : {}) });
  switch (m.type) {
    case 'start':
      robot.running = true;
      robot.fallen = false;
      robot.theta = 0;
      robot.osc = 0;
      robot.oscRate = 0;
      robot.ticks = 0;
      robot.theta_est = 0;
      ack();
      return broadcast({ v: 1, type: 'event', name: 'start', t: robot.t });
    case 'reset': {
      const keep = { controller: robot.controller, preset: robot.preset, gains: robot.gains };
      robot = { ...initialRobot(), ...keep };
      ack();
      return broadcast({ v: 1, type: 'event', name: 'reset', t: 0 });
    }
    case 'pause':
      if (typeof m.paused !== 'boolean') return refuse('pause.paused must be a boolean', 'pause');
      robot.paused = m.paused;
      ack();
      return broadcast({ v: 1, type: 'event', name: m.paused ? 'pause' : 'resume', t: robot.t });
    case 'drive':
      if (!finite(m.vref) || Math.abs(m.vref) > 50 || !finite(m.xiref) || Math.abs(m.xiref) > 360) {
        return refuse('drive needs vref in [-50, 50] cm/s and xiref in [-360, 360] deg/s', 'drive');
      }
      robot.vref = m.vref / 100;
      robot.xiref = (m.xiref * Math.PI) / 180;
      robot.lastDriveAt = Date.now();
      return ack();
    case 'push': {
      const duration = m.duration ?? 0.1;
      if ((m.direction !== 'forward' && m.direction !== 'back') || !finite(m.force) || m.force < 0 || m.force > 20
        || !finite(duration) || duration < 0 || duration > 1) {
        return refuse('push needs direction forward|back, force in [0, 20] N, duration in [0, 1] s', 'push');
      }
      robot.pushSign = (m.direction === 'forward' ? 1 : -1) * (m.force / 3);
      robot.pushUntil = robot.t + duration;
      return ack();
    }
    case 'gains':
      for (const name of GAIN_NAMES) {
        if (m[name] === undefined) continue;
        if (!finite(m[name]) || m[name] < 0 || m[name] > 5) return refuse(`${name} must be in [0, 5]`, 'gains');
      }
      for (const name of GAIN_NAMES) if (m[name] !== undefined) robot.gains[name] = m[name];
      return ack();
    case 'controller':
    case 'preset':
    case 'scenario': {
      const list = { controller: HELLO.controllers, preset: HELLO.presets, scenario: HELLO.scenarios }[m.type];
      if (!list.includes(m.name)) return refuse(`unknown ${m.type} ${JSON.stringify(m.name)}`, m.type);
      const keep = { controller: robot.controller, preset: robot.preset, gains: robot.gains };
      if (m.type !== 'scenario') keep[m.type] = m.name;
      robot = { ...initialRobot(), ...keep };
      ack();
      return broadcast({ v: 1, type: 'event', name: 'reset', t: 0 });
    }
    case 'record':
      if (m.action !== 'start' && m.action !== 'stop') return refuse('record.action must be start or stop', 'record');
      robot.recording = m.action === 'start';
      return ack(m.action === 'start' ? { path: 'out/mock-recording.csv' } : { path: 'out/mock-recording.csv' });
    case 'replay':
      return refuse('the mock server cannot replay', 'replay');
    default:
      return refuse(`unknown type ${JSON.stringify(m.type)}`);
  }
}

const HELLO = {
  v: 1,
  type: 'hello',
  server: 'geeros',
  version: '0.0.0-mock',
  controllers: ['stock', 'lqr', 'place'],
  presets: ['document', 'program', 'manual'],
  scenarios: ['push-recovery', 'drive-square'],
  controller: 'stock',
  preset: 'document',
  programs: ['geeros'],
  program: 'geeros',
  geometry: { W: 0.17, R: 0.045 },
  yaw_sign: -1,
};

wss.on('connection', (ws) => {
  ws.send(JSON.stringify({ ...HELLO, controller: robot.controller, preset: robot.preset }));
  ws.on('message', (data, isBinary) => {
    if (isBinary) return ws.send(JSON.stringify({ v: 1, type: 'error', message: 'binary frames are not accepted' }));
    handle(ws, data.toString('utf8'));
  });
});

let steps = 0;
setInterval(() => {
  step();
  steps += 1;
  if (steps % 2 === 0) broadcast(publicState()); // 50 Hz
}, DT * 1000);

server.listen(port, host, () => {
  const address = server.address();
  console.log(`mock-server listening on http://${host}:${address.port}/ (static: ${staticDir})`);
});

for (const signal of ['SIGINT', 'SIGTERM']) process.on(signal, () => process.exit(0));
