// Units, ring buffers and the store.
import { describe, expect, it } from 'vitest';
import { validateServerMessage, type StateMessage } from '../src/protocol';
import {
  CockpitStore,
  PathHistory,
  PlotHistory,
  RingBuffer,
  ValueHistory,
  cmpsToMps,
  degToRad,
  mpsToCmps,
  radToDeg,
} from '../src/state';
import { goodHello, goodState } from './fixtures';

function state(overrides: Record<string, unknown> = {}): StateMessage {
  const r = validateServerMessage(goodState(overrides));
  if (!r.ok || r.message.type !== 'state') throw new Error('fixture invalid');
  return r.message;
}

describe('unit conversions', () => {
  it('rad <-> deg and m/s <-> cm/s', () => {
    expect(radToDeg(Math.PI)).toBeCloseTo(180, 12);
    expect(radToDeg(1)).toBeCloseTo(57.29577951308232, 12);
    expect(degToRad(90)).toBeCloseTo(Math.PI / 2, 15);
    expect(degToRad(radToDeg(0.123))).toBeCloseTo(0.123, 15);
    expect(mpsToCmps(0.5)).toBeCloseTo(50, 12);
    expect(cmpsToMps(50)).toBeCloseTo(0.5, 15);
  });
});

describe('RingBuffer', () => {
  it('keeps the newest values, oldest first', () => {
    const rb = new RingBuffer(3);
    expect(rb.toArray()).toEqual([]);
    expect(rb.last()).toBeUndefined();
    [1, 2, 3, 4, 5].forEach((v) => rb.push(v));
    expect(rb.length).toBe(3);
    expect(rb.toArray()).toEqual([3, 4, 5]);
    expect(rb.at(0)).toBe(3);
    expect(rb.last()).toBe(5);
    expect(() => rb.at(3)).toThrow(RangeError);
    rb.clear();
    expect(rb.length).toBe(0);
    expect(() => new RingBuffer(0)).toThrow(RangeError);
  });
});

describe('PlotHistory', () => {
  it('stores display units and keeps a 10 s window', () => {
    const h = new PlotHistory(1000, 10);
    for (let i = 0; i <= 750; i += 1) {
      h.add(state({ t: i * 0.02, theta: 0.1, v_m: 0.25, xi: 1, V_RD: 2 }));
    }
    const [t, theta, v, xi, vrd] = h.columns(['theta', 'v_m', 'xi', 'V_RD']);
    if (t === undefined || theta === undefined || v === undefined || xi === undefined || vrd === undefined) throw new Error();
    expect(t[t.length - 1]).toBeCloseTo(15, 9);
    expect(t[0]).toBeGreaterThanOrEqual(5 - 1e-9);
    expect(t.length).toBe(501); // 5.00 .. 15.00 s at 50 Hz
    expect(theta[0]).toBeCloseTo(radToDeg(0.1), 12);
    expect(v[0]).toBeCloseTo(25, 12);
    expect(xi[0]).toBeCloseTo(radToDeg(1), 12);
    expect(vrd[0]).toBe(2);
  });

  it('starts afresh when simulated time goes back (reset, replay)', () => {
    const h = new PlotHistory(100, 10);
    h.add(state({ t: 5 }));
    h.add(state({ t: 5.02 }));
    h.add(state({ t: 0 }));
    expect(h.t.toArray()).toEqual([0]);
  });
});

describe('PathHistory', () => {
  it('thins points closer than the spacing', () => {
    const p = new PathHistory(10, 0.01);
    p.add(0, 0);
    p.add(0.005, 0);
    p.add(0.011, 0);
    expect(p.x.toArray()).toEqual([0, 0.011]);
  });
});

describe('CockpitStore', () => {
  it('tracks max |theta| since the last start and gives frozen snapshots', () => {
    const store = new CockpitStore();
    store.onState(state({ theta: -0.3 }));
    expect(store.maxAbsTheta).toBeCloseTo(0.3, 15);
    store.markStart();
    store.onState(state({ t: 2, theta: 0.05 }));
    store.onState(state({ t: 2.02, theta: -0.07 }));
    expect(store.maxAbsTheta).toBeCloseTo(0.07, 15);
    store.onEvent({ v: 1, type: 'event', name: 'start', t: 2.02 });
    expect(store.maxAbsTheta).toBe(0);
    const snap = store.snapshot();
    expect(Object.isFrozen(snap)).toBe(true);
    expect(Object.isFrozen(snap.state)).toBe(true);
    expect(snap.state?.theta).toBeCloseTo(-0.07, 15);
    expect(snap.lastEvent?.name).toBe('start');
    expect(snap.connected).toBe(false);
  });

  it('clears plots and path on a reset event', () => {
    const store = new CockpitStore();
    store.onState(state({ t: 1, x_m: 0 }));
    store.onState(state({ t: 1.02, x_m: 0.5 }));
    store.onEvent({ v: 1, type: 'event', name: 'reset', t: 1.02 });
    expect(store.path.length).toBe(0);
    expect(store.plots.t.length).toBe(0);
  });
});

describe('yaw sign and program values', () => {
  it('plots the yaw rate with the hello\'s sign, as /ws and MyViz show it', () => {
    const store = new CockpitStore();
    const hello = validateServerMessage(goodHello({ yaw_sign: -1 }));
    if (!hello.ok || hello.message.type !== 'hello') throw new Error('fixture invalid');
    store.onHello(hello.message);
    store.onState(state({ xi: 0.5, xiref: 0.25 })); // turning left in the model's sign
    expect(store.yawSign).toBe(-1);
    expect(store.plots.series.xi.last()).toBeCloseTo(-radToDeg(0.5), 12);
    expect(store.plots.series.xiref.last()).toBeCloseTo(-radToDeg(0.25), 12);
  });

  it('keeps the program\'s /ws keys and restarts on a program change', () => {
    const h = new ValueHistory(10, 5);
    h.add(state({ t: 0, program: 'tension', values: { Temps: 0, Consigne: 1 } }));
    h.add(state({ t: 0.02, program: 'tension', values: { Temps: 0.02, Consigne: 2, omegaDroit: 0.5 } }));
    const [t, consigne, omega] = h.columns(['Consigne', 'omegaDroit']);
    expect(t).toEqual([0, 0.02]);
    expect(consigne).toEqual([1, 2]);
    expect(omega?.[0]).toBeNaN(); // a key appearing late is padded
    expect(omega?.[1]).toBe(0.5);
    h.add(state({ t: 1, program: 'vitesse', values: { Consigne: 3 } }));
    expect(h.columns(['Consigne'])).toEqual([[1], [3]]);
  });
});
