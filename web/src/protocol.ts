/**
 * The cockpit channel `/twin`, version 1 (docs/protocol.md).
 *
 * Validation of every server -> client message and construction of every
 * client -> server message. No DOM, no WebSocket: pure data in, data out, so
 * that it is unit-tested (test/protocol.test.ts) and mirrors
 * `geeros.server.schema` on the Python side.
 */

import {
  MULTIPLIERS,
  PUSH_DURATION_RANGE_S,
  PUSH_FORCE_RANGE_N,
  TWIN_GAIN_RANGE,
  VREF_LIMIT_CMPS,
  XIREF_LIMIT_DEGPS,
} from './spec.generated';

export const PROTOCOL_VERSION = 1;

/** Event names the server may announce (docs/protocol.md, `event`). */
export const EVENT_NAMES = ['start', 'fall', 'reset', 'pause', 'resume', 'replay_end'] as const;
export type EventName = (typeof EVENT_NAMES)[number];

/** The remote gain multipliers (geeros.robot, through spec.generated.ts). */
export const GAIN_NAMES = MULTIPLIERS;
export type GainName = (typeof GAIN_NAMES)[number];
export type Gains = Record<GainName, number>;

/** Limits of the client -> server commands (docs/protocol.md, client -> server table). */
export const LIMITS = {
  /** `drive.vref`, cm/s. */
  vref: VREF_LIMIT_CMPS,
  /** `drive.xiref`, deg/s. */
  xiref: XIREF_LIMIT_DEGPS,
  /** `push.force`, N (0..20). */
  pushForce: PUSH_FORCE_RANGE_N[1],
  /** `push.duration`, s (0..1). */
  pushDuration: PUSH_DURATION_RANGE_S[1],
  /** Gain multipliers, 0..5. */
  gain: TWIN_GAIN_RANGE[1],
} as const;

// ---------------------------------------------------------------- server -> client

export interface HelloMessage {
  v: 1;
  type: 'hello';
  server: 'geeros';
  version: string;
  controllers: string[];
  presets: string[];
  scenarios: string[];
  controller: string;
  preset: string;
  /** The robot's programs (programs.generated.ts describes each). */
  programs: string[];
  /** The running program. */
  program: string;
  /** The running robot's track W and wheel radius R, m (its parameter preset). */
  geometry: { W: number; R: number };
  /** Sign of the yaw rates on /ws and in MyViz relative to the model's (-1: > 0 turning right). */
  yaw_sign: number;
}

/** One sample of the twin, SI units, angles in rad (docs/protocol.md, `state`). */
export interface StateMessage {
  v: 1;
  type: 'state';
  /** Simulated time, s. */
  t: number;
  /** Position on the floor, m (world x forward at psi = 0, y to the left). */
  x_m: number;
  y_m: number;
  /** Heading, rad, > 0 turning left (counter-clockwise seen from above). */
  psi: number;
  /** Mean wheel angle, rad (v_m = R dtheta_m/dt). */
  theta_m: number;
  /** Body tilt, rad, > 0 forward. */
  theta: number;
  /** Longitudinal speed, m/s. */
  v_m: number;
  /** Tilt rate, rad/s. */
  omega: number;
  /** Yaw rate, rad/s. */
  xi: number;
  /** The controller's tilt estimate, rad. */
  theta_est: number;
  /** Speed set-point, m/s. */
  vref: number;
  /** Yaw-rate set-point, rad/s. */
  xiref: number;
  /** Applied motor voltages, V (right, left). */
  V_RD: number;
  V_RG: number;
  running: boolean;
  fallen: boolean;
  paused: boolean;
  replaying: boolean;
  recording: boolean;
  /** Missed control deadlines since start. */
  missed: number;
  /** Control periods run. */
  ticks: number;
  gains: Gains;
  controller: string;
  preset: string;
  /** The running program. */
  program: string;
  /** The program's /ws keys now, as numbers (its dashboard's values). */
  values: Record<string, number>;
}

export interface AckMessage {
  v: 1;
  type: 'ack';
  request: string;
  detail?: Record<string, unknown>;
}

export interface ErrorMessage {
  v: 1;
  type: 'error';
  message: string;
  request?: string;
}

export interface EventMessage {
  v: 1;
  type: 'event';
  name: EventName;
  t: number;
}

export type ServerMessage = HelloMessage | StateMessage | AckMessage | ErrorMessage | EventMessage;

export type ParseResult = { ok: true; message: ServerMessage } | { ok: false; error: string };

/** Numeric fields of `state`, all required and finite. */
export const STATE_NUMBER_FIELDS = [
  't',
  'x_m',
  'y_m',
  'psi',
  'theta_m',
  'theta',
  'v_m',
  'omega',
  'xi',
  'theta_est',
  'vref',
  'xiref',
  'V_RD',
  'V_RG',
] as const;

/** Boolean fields of `state`, all required. */
export const STATE_BOOLEAN_FIELDS = ['running', 'fallen', 'paused', 'replaying', 'recording'] as const;

/** Counters of `state`: required non-negative integers. */
export const STATE_COUNTER_FIELDS = ['missed', 'ticks'] as const;

class InvalidMessage extends Error {}

type Obj = Record<string, unknown>;

function isObject(value: unknown): value is Obj {
  return typeof value === 'object' && value !== null && !Array.isArray(value);
}

function finite(o: Obj, key: string): number {
  const value = o[key];
  if (typeof value !== 'number' || !Number.isFinite(value)) {
    throw new InvalidMessage(`field '${key}' must be a finite number, got ${describe(value)}`);
  }
  return value;
}

function bool(o: Obj, key: string): boolean {
  const value = o[key];
  if (typeof value !== 'boolean') {
    throw new InvalidMessage(`field '${key}' must be a boolean, got ${describe(value)}`);
  }
  return value;
}

function str(o: Obj, key: string): string {
  const value = o[key];
  if (typeof value !== 'string') {
    throw new InvalidMessage(`field '${key}' must be a string, got ${describe(value)}`);
  }
  return value;
}

function optionalStr(o: Obj, key: string): string | undefined {
  return o[key] === undefined ? undefined : str(o, key);
}

function counter(o: Obj, key: string): number {
  const value = finite(o, key);
  if (!Number.isInteger(value) || value < 0) {
    throw new InvalidMessage(`field '${key}' must be a non-negative integer, got ${value}`);
  }
  return value;
}

function strList(o: Obj, key: string): string[] {
  const value = o[key];
  if (!Array.isArray(value) || !value.every((item) => typeof item === 'string')) {
    throw new InvalidMessage(`field '${key}' must be a list of strings, got ${describe(value)}`);
  }
  return [...(value as string[])];
}

function describe(value: unknown): string {
  if (value === undefined) return 'nothing (missing)';
  if (typeof value === 'number') return String(value);
  try {
    const text = JSON.stringify(value);
    return text.length > 40 ? `${text.slice(0, 40)}...` : text;
  } catch {
    return typeof value;
  }
}

function validateHello(o: Obj): HelloMessage {
  if (o['server'] !== 'geeros') {
    throw new InvalidMessage(`field 'server' must be "geeros", got ${describe(o['server'])}`);
  }
  return {
    v: 1,
    type: 'hello',
    server: 'geeros',
    version: str(o, 'version'),
    controllers: strList(o, 'controllers'),
    presets: strList(o, 'presets'),
    scenarios: strList(o, 'scenarios'),
    controller: str(o, 'controller'),
    preset: str(o, 'preset'),
    programs: strList(o, 'programs'),
    program: str(o, 'program'),
    geometry: validateGeometry(o),
    yaw_sign: validateYawSign(o),
  };
}

function validateGeometry(o: Obj): { W: number; R: number } {
  const g = o['geometry'];
  if (!isObject(g)) throw new InvalidMessage(`field 'geometry' must be an object, got ${describe(g)}`);
  const W = finite(g, 'W');
  const R = finite(g, 'R');
  if (!(W > 0 && R > 0)) throw new InvalidMessage(`geometry W, R must be > 0, got ${W}, ${R}`);
  return { W, R };
}

function validateYawSign(o: Obj): number {
  const value = o['yaw_sign'];
  if (value !== 1 && value !== -1) throw new InvalidMessage(`field 'yaw_sign' must be 1 or -1, got ${describe(value)}`);
  return value;
}

function validateValues(o: Obj): Record<string, number> {
  const v = o['values'];
  if (!isObject(v)) throw new InvalidMessage(`field 'values' must be an object, got ${describe(v)}`);
  const out: Record<string, number> = {};
  for (const key of Object.keys(v)) out[key] = finite(v, key);
  return out;
}

function validateGains(o: Obj): Gains {
  const g = o['gains'];
  if (!isObject(g)) {
    throw new InvalidMessage(`field 'gains' must be an object, got ${describe(g)}`);
  }
  const gains = {} as Gains;
  for (const name of GAIN_NAMES) {
    const value = g[name];
    if (typeof value !== 'number' || !Number.isFinite(value)) {
      throw new InvalidMessage(`field 'gains.${name}' must be a finite number, got ${describe(value)}`);
    }
    gains[name] = value;
  }
  return gains;
}

function validateState(o: Obj): StateMessage {
  const numbers = {} as Record<(typeof STATE_NUMBER_FIELDS)[number], number>;
  for (const key of STATE_NUMBER_FIELDS) numbers[key] = finite(o, key);
  const flags = {} as Record<(typeof STATE_BOOLEAN_FIELDS)[number], boolean>;
  for (const key of STATE_BOOLEAN_FIELDS) flags[key] = bool(o, key);
  const counters = {} as Record<(typeof STATE_COUNTER_FIELDS)[number], number>;
  for (const key of STATE_COUNTER_FIELDS) counters[key] = counter(o, key);
  return {
    v: 1,
    type: 'state',
    ...numbers,
    ...flags,
    ...counters,
    gains: validateGains(o),
    controller: str(o, 'controller'),
    preset: str(o, 'preset'),
    program: str(o, 'program'),
    values: validateValues(o),
  };
}

function validateAck(o: Obj): AckMessage {
  const message: AckMessage = { v: 1, type: 'ack', request: str(o, 'request') };
  const detail = o['detail'];
  if (detail !== undefined) {
    if (!isObject(detail)) {
      throw new InvalidMessage(`field 'detail' must be an object, got ${describe(detail)}`);
    }
    message.detail = { ...detail };
  }
  return message;
}

function validateError(o: Obj): ErrorMessage {
  const message: ErrorMessage = { v: 1, type: 'error', message: str(o, 'message') };
  const request = optionalStr(o, 'request');
  if (request !== undefined) message.request = request;
  return message;
}

function validateEvent(o: Obj): EventMessage {
  const name = str(o, 'name');
  if (!(EVENT_NAMES as readonly string[]).includes(name)) {
    throw new InvalidMessage(`unknown event name ${describe(name)}`);
  }
  return { v: 1, type: 'event', name: name as EventName, t: finite(o, 't') };
}

/**
 * Validate a decoded server message.
 *
 * Unknown extra fields are dropped (forward compatible); missing, wrongly typed or
 * non-finite required fields, a wrong version and unknown types are refused.
 */
export function validateServerMessage(value: unknown): ParseResult {
  try {
    if (!isObject(value)) throw new InvalidMessage(`message must be a JSON object, got ${describe(value)}`);
    if (value['v'] !== PROTOCOL_VERSION) {
      throw new InvalidMessage(`unsupported protocol version ${describe(value['v'])} (expected 1)`);
    }
    const type = value['type'];
    switch (type) {
      case 'hello':
        return { ok: true, message: validateHello(value) };
      case 'state':
        return { ok: true, message: validateState(value) };
      case 'ack':
        return { ok: true, message: validateAck(value) };
      case 'error':
        return { ok: true, message: validateError(value) };
      case 'event':
        return { ok: true, message: validateEvent(value) };
      default:
        throw new InvalidMessage(`unknown message type ${describe(type)}`);
    }
  } catch (err) {
    if (err instanceof InvalidMessage) {
      const type = isObject(value) && typeof value['type'] === 'string' ? `${value['type']}: ` : '';
      return { ok: false, error: type + err.message };
    }
    throw err;
  }
}

/** Decode and validate one WebSocket text frame from the server. */
export function parseServerMessage(text: string): ParseResult {
  let value: unknown;
  try {
    value = JSON.parse(text);
  } catch {
    return { ok: false, error: 'message is not valid JSON' };
  }
  return validateServerMessage(value);
}

// ---------------------------------------------------------------- client -> server

export type PushDirection = 'forward' | 'back';

export type ClientMessage =
  | { v: 1; type: 'start' }
  | { v: 1; type: 'reset' }
  | { v: 1; type: 'pause'; paused: boolean }
  | { v: 1; type: 'drive'; vref: number; xiref: number }
  | { v: 1; type: 'push'; direction: PushDirection; force: number; duration?: number; height?: number }
  | ({ v: 1; type: 'gains' } & Partial<Gains>)
  | { v: 1; type: 'controller'; name: string }
  | { v: 1; type: 'preset'; name: string }
  | { v: 1; type: 'scenario'; name: string }
  | { v: 1; type: 'program'; name: string }
  | { v: 1; type: 'ws'; values: Record<string, number> }
  | { v: 1; type: 'record'; action: 'start' | 'stop' }
  | { v: 1; type: 'replay'; path: string };

/** Thrown by the builders when asked for a message the protocol would refuse. */
export class ProtocolError extends RangeError {}

function checkRange(name: string, value: number, lo: number, hi: number): number {
  if (!Number.isFinite(value) || value < lo || value > hi) {
    throw new ProtocolError(`${name} must be a finite number in [${lo}, ${hi}], got ${value}`);
  }
  return value;
}

function checkName(name: string, value: string): string {
  if (value.length === 0) throw new ProtocolError(`${name} must be a non-empty string`);
  return value;
}

export function startMessage(): ClientMessage {
  return { v: 1, type: 'start' };
}

export function resetMessage(): ClientMessage {
  return { v: 1, type: 'reset' };
}

export function pauseMessage(paused: boolean): ClientMessage {
  return { v: 1, type: 'pause', paused };
}

/**
 * Speed and yaw-rate set-points.
 *
 * @param vref speed set-point, cm/s, in [-50, 50]
 * @param xiref yaw-rate set-point, deg/s, in [-360, 360] (> 0 turns left)
 */
export function driveMessage(vref: number, xiref: number): ClientMessage {
  return {
    v: 1,
    type: 'drive',
    vref: checkRange('vref (cm/s)', vref, -LIMITS.vref, LIMITS.vref),
    xiref: checkRange('xiref (deg/s)', xiref, -LIMITS.xiref, LIMITS.xiref),
  };
}

/**
 * A horizontal push on the body.
 *
 * @param force N, in [0, 20]
 * @param duration s, in [0, 1]; the server's default (0.1 s) when omitted
 * @param height m above the axle, > 0; the body top `a` when omitted
 */
export function pushMessage(
  direction: PushDirection,
  force: number,
  duration?: number,
  height?: number,
): ClientMessage {
  if (direction !== 'forward' && direction !== 'back') {
    throw new ProtocolError(`push direction must be "forward" or "back", got ${String(direction)}`);
  }
  const message: ClientMessage = {
    v: 1,
    type: 'push',
    direction,
    force: checkRange('push force (N)', force, 0, LIMITS.pushForce),
  };
  if (duration !== undefined) message.duration = checkRange('push duration (s)', duration, 0, LIMITS.pushDuration);
  if (height !== undefined) message.height = checkRange('push height (m)', height, 0, Number.MAX_VALUE);
  return message;
}

/** Gain multipliers: any subset of Kp2, Ki2, Kpxi2, Kixi2, each in [0, 5]. */
export function gainsMessage(gains: Partial<Gains>): ClientMessage {
  const message: { v: 1; type: 'gains' } & Partial<Gains> = { v: 1, type: 'gains' };
  let count = 0;
  for (const name of GAIN_NAMES) {
    const value = gains[name];
    if (value === undefined) continue;
    message[name] = checkRange(name, value, 0, LIMITS.gain);
    count += 1;
  }
  const unknown = Object.keys(gains).filter((k) => !(GAIN_NAMES as readonly string[]).includes(k));
  if (unknown.length > 0) throw new ProtocolError(`unknown gain(s): ${unknown.join(', ')}`);
  if (count === 0) throw new ProtocolError('a gains message needs at least one gain');
  return message;
}

export function controllerMessage(name: string): ClientMessage {
  return { v: 1, type: 'controller', name: checkName('controller name', name) };
}

export function presetMessage(name: string): ClientMessage {
  return { v: 1, type: 'preset', name: checkName('preset name', name) };
}

export function scenarioMessage(name: string): ClientMessage {
  return { v: 1, type: 'scenario', name: checkName('scenario name', name) };
}

export function programMessage(name: string): ClientMessage {
  return { v: 1, type: 'program', name: checkName('program name', name) };
}

/**
 * The running program's own /ws keys (its dashboard's controls), read by the program as
 * a /ws message is.
 */
export function wsMessage(values: Record<string, number>): ClientMessage {
  const keys = Object.keys(values);
  if (keys.length === 0) throw new ProtocolError('a ws message needs at least one key');
  for (const key of keys) checkRange(key, values[key] as number, -Number.MAX_VALUE, Number.MAX_VALUE);
  return { v: 1, type: 'ws', values: { ...values } };
}

export function recordMessage(action: 'start' | 'stop'): ClientMessage {
  if (action !== 'start' && action !== 'stop') {
    throw new ProtocolError(`record action must be "start" or "stop", got ${String(action)}`);
  }
  return { v: 1, type: 'record', action };
}

export function replayMessage(path: string): ClientMessage {
  return { v: 1, type: 'replay', path: checkName('replay path', path) };
}

/** The text frame to send. */
export function encodeClientMessage(message: ClientMessage): string {
  return JSON.stringify(message);
}
