// Validation and construction of /twin messages, against docs/protocol.md.
import { describe, expect, it } from 'vitest';
import {
  STATE_BOOLEAN_FIELDS,
  STATE_COUNTER_FIELDS,
  STATE_NUMBER_FIELDS,
  ProtocolError,
  controllerMessage,
  driveMessage,
  encodeClientMessage,
  gainsMessage,
  parseServerMessage,
  pauseMessage,
  presetMessage,
  pushMessage,
  recordMessage,
  replayMessage,
  resetMessage,
  scenarioMessage,
  startMessage,
  validateServerMessage,
} from '../src/protocol';
import { goodHello, goodState } from './fixtures';

function without(obj: Record<string, unknown>, key: string): Record<string, unknown> {
  const copy = { ...obj };
  delete copy[key];
  return copy;
}

describe('server messages: well formed', () => {
  it('accepts a state and keeps every field', () => {
    const result = validateServerMessage(goodState());
    expect(result.ok).toBe(true);
    if (!result.ok || result.message.type !== 'state') throw new Error('not a state');
    expect(result.message).toEqual(goodState());
  });

  it('accepts hello, ack (with and without detail), error, every event', () => {
    expect(validateServerMessage(goodHello()).ok).toBe(true);
    expect(validateServerMessage({ v: 1, type: 'ack', request: 'start' })).toEqual({
      ok: true,
      message: { v: 1, type: 'ack', request: 'start' },
    });
    const ack = validateServerMessage({ v: 1, type: 'ack', request: 'record', detail: { path: 'out/rec.csv' } });
    expect(ack).toEqual({ ok: true, message: { v: 1, type: 'ack', request: 'record', detail: { path: 'out/rec.csv' } } });
    expect(validateServerMessage({ v: 1, type: 'error', message: 'bad', request: 'push' }).ok).toBe(true);
    expect(validateServerMessage({ v: 1, type: 'error', message: 'bad' }).ok).toBe(true);
    for (const name of ['start', 'fall', 'reset', 'pause', 'resume', 'replay_end']) {
      expect(validateServerMessage({ v: 1, type: 'event', name, t: 3.5 }).ok).toBe(true);
    }
  });

  it('drops unknown extra fields (forward compatible)', () => {
    const result = validateServerMessage(goodState({ extra: 'x' }));
    expect(result.ok).toBe(true);
    if (result.ok) expect('extra' in result.message).toBe(false);
  });

  it('parses text frames', () => {
    expect(parseServerMessage(JSON.stringify(goodState())).ok).toBe(true);
  });
});

describe('server messages: malformed', () => {
  const refused = (value: unknown): string => {
    const result = validateServerMessage(value);
    if (result.ok) throw new Error(`accepted ${JSON.stringify(value)}`);
    return result.error;
  };

  it('refuses non-objects, bad JSON, wrong version, unknown type', () => {
    expect(parseServerMessage('{not json').ok).toBe(false);
    expect(refused(null)).toMatch(/object/);
    expect(refused([1, 2])).toMatch(/object/);
    expect(refused('state')).toMatch(/object/);
    expect(refused(goodState({ v: 2 }))).toMatch(/version/);
    expect(refused(without(goodState(), 'v'))).toMatch(/version/);
    expect(refused(goodState({ v: '1' }))).toMatch(/version/);
    expect(refused(goodState({ type: 'telemetry' }))).toMatch(/unknown message type/);
    expect(refused(without(goodState(), 'type'))).toMatch(/unknown message type/);
  });

  it.each(STATE_NUMBER_FIELDS)('refuses a state whose %s is missing, a string or not finite', (key) => {
    expect(refused(without(goodState(), key))).toContain(key);
    expect(refused(goodState({ [key]: '0.5' }))).toContain(key);
    expect(refused(goodState({ [key]: null }))).toContain(key); // JSON's NaN/Infinity arrive as null
    expect(refused(goodState({ [key]: Number.NaN }))).toContain(key);
    expect(refused(goodState({ [key]: Number.POSITIVE_INFINITY }))).toContain(key);
  });

  it.each(STATE_BOOLEAN_FIELDS)('refuses a state whose %s is missing or not a boolean', (key) => {
    expect(refused(without(goodState(), key))).toContain(key);
    expect(refused(goodState({ [key]: 1 }))).toContain(key);
    expect(refused(goodState({ [key]: 'true' }))).toContain(key);
  });

  it.each(STATE_COUNTER_FIELDS)('refuses a state whose %s is negative or fractional', (key) => {
    expect(refused(goodState({ [key]: -1 }))).toContain(key);
    expect(refused(goodState({ [key]: 1.5 }))).toContain(key);
    expect(refused(without(goodState(), key))).toContain(key);
  });

  it('refuses bad gains, controller, preset', () => {
    expect(refused(without(goodState(), 'gains'))).toContain('gains');
    expect(refused(goodState({ gains: [1, 1, 1, 1] }))).toContain('gains');
    expect(refused(goodState({ gains: { Kp2: 1, Ki2: 1, Kpxi2: 1 } }))).toContain('gains.Kixi2');
    expect(refused(goodState({ gains: { Kp2: 1, Ki2: '1', Kpxi2: 1, Kixi2: 1 } }))).toContain('gains.Ki2');
    expect(refused(goodState({ controller: 3 }))).toContain('controller');
    expect(refused(without(goodState(), 'preset'))).toContain('preset');
  });

  it('refuses bad hello, ack, error, event', () => {
    expect(refused(goodHello({ server: 'other' }))).toContain('server');
    expect(refused(goodHello({ controllers: 'stock' }))).toContain('controllers');
    expect(refused(goodHello({ presets: ['a', 2] }))).toContain('presets');
    expect(refused(without(goodHello(), 'scenarios'))).toContain('scenarios');
    expect(refused(without(goodHello(), 'version'))).toContain('version');
    expect(refused(goodHello({ geometry: { W: 0.14 } }))).toContain("'R'");
    expect(refused(goodHello({ geometry: { W: -1, R: 0.045 } }))).toContain('> 0');
    expect(refused(goodHello({ yaw_sign: 2 }))).toContain('yaw_sign');
    expect(refused(without(goodHello(), 'program'))).toContain('program');
    expect(refused(goodState({ values: { Temps: '1.00' } }))).toContain('Temps');
    expect(refused({ v: 1, type: 'ack' })).toContain('request');
    expect(refused({ v: 1, type: 'ack', request: 'record', detail: 'x' })).toContain('detail');
    expect(refused({ v: 1, type: 'ack', request: 'record', detail: null })).toContain('detail');
    expect(refused({ v: 1, type: 'error' })).toContain('message');
    expect(refused({ v: 1, type: 'error', message: 'x', request: 5 })).toContain('request');
    expect(refused({ v: 1, type: 'event', name: 'explode', t: 1 })).toMatch(/event name/);
    expect(refused({ v: 1, type: 'event', name: 'fall' })).toContain("'t'");
  });
});

describe('client messages', () => {
  it('builds the commands exactly as the protocol names them', () => {
    expect(startMessage()).toEqual({ v: 1, type: 'start' });
    expect(resetMessage()).toEqual({ v: 1, type: 'reset' });
    expect(pauseMessage(true)).toEqual({ v: 1, type: 'pause', paused: true });
    expect(driveMessage(50, -180)).toEqual({ v: 1, type: 'drive', vref: 50, xiref: -180 });
    expect(pushMessage('forward', 3, 0.1)).toEqual({ v: 1, type: 'push', direction: 'forward', force: 3, duration: 0.1 });
    expect(pushMessage('back', 3)).toEqual({ v: 1, type: 'push', direction: 'back', force: 3 });
    expect(pushMessage('back', 2, 0.2, 0.15)).toEqual({
      v: 1,
      type: 'push',
      direction: 'back',
      force: 2,
      duration: 0.2,
      height: 0.15,
    });
    expect(gainsMessage({ Kp2: 1.5 })).toEqual({ v: 1, type: 'gains', Kp2: 1.5 });
    expect(controllerMessage('lqr')).toEqual({ v: 1, type: 'controller', name: 'lqr' });
    expect(scenarioMessage('push')).toEqual({ v: 1, type: 'scenario', name: 'push' });
    expect(recordMessage('stop')).toEqual({ v: 1, type: 'record', action: 'stop' });
    expect(replayMessage('out/a.csv')).toEqual({ v: 1, type: 'replay', path: 'out/a.csv' });
    expect(JSON.parse(encodeClientMessage(driveMessage(10, 0)))).toEqual({ v: 1, type: 'drive', vref: 10, xiref: 0 });
  });

  it('refuses what the server would refuse', () => {
    expect(() => driveMessage(50.01, 0)).toThrow(ProtocolError);
    expect(() => driveMessage(0, -360.5)).toThrow(ProtocolError);
    expect(() => driveMessage(Number.NaN, 0)).toThrow(ProtocolError);
    expect(() => pushMessage('forward', 21)).toThrow(ProtocolError);
    expect(() => pushMessage('forward', -1)).toThrow(ProtocolError);
    expect(() => pushMessage('forward', 3, 1.5)).toThrow(ProtocolError);
    expect(() => pushMessage('sideways' as 'forward', 3)).toThrow(ProtocolError);
    expect(() => gainsMessage({})).toThrow(ProtocolError);
    expect(() => gainsMessage({ Kp2: 5.5 })).toThrow(ProtocolError);
    expect(() => gainsMessage({ Kp2: -0.1 })).toThrow(ProtocolError);
    expect(() => gainsMessage({ Kd2: 1 } as never)).toThrow(ProtocolError);
    expect(() => controllerMessage('')).toThrow(ProtocolError);
    expect(() => presetMessage('')).toThrow(ProtocolError);
  });

  it('accepts the range ends', () => {
    expect(driveMessage(-50, 360).type).toBe('drive');
    expect(pushMessage('back', 20, 1).type).toBe('push');
    expect(pushMessage('back', 0, 0).type).toBe('push');
    expect(gainsMessage({ Kp2: 0, Ki2: 5, Kpxi2: 0, Kixi2: 5 }).type).toBe('gains');
  });
});
