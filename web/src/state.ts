/**
 * The cockpit's state store: the latest validated messages, unit conversions for
 * display, and the ring buffers behind the plots and the path on the floor.
 *
 * No DOM and no physics: it only records what the server reports.
 */

import type { EventMessage, HelloMessage, StateMessage } from './protocol';
import { CM_PER_M, M_PER_CM } from './spec.generated';

// ---------------------------------------------------------------- units

const DEG_PER_RAD = 180 / Math.PI;

/** rad -> deg (also rad/s -> deg/s). */
export function radToDeg(rad: number): number {
  return rad * DEG_PER_RAD;
}

/** deg -> rad (also deg/s -> rad/s). */
export function degToRad(deg: number): number {
  return deg / DEG_PER_RAD;
}

/** m/s -> cm/s. */
export function mpsToCmps(mps: number): number {
  return mps * CM_PER_M;
}

/** cm/s -> m/s. */
export function cmpsToMps(cmps: number): number {
  return cmps * M_PER_CM;
}

// ---------------------------------------------------------------- ring buffer

/** Fixed-capacity FIFO of numbers; the oldest value is dropped when full. */
export class RingBuffer {
  private readonly data: Float64Array;
  private start = 0;
  private count = 0;

  constructor(readonly capacity: number) {
    if (!Number.isInteger(capacity) || capacity <= 0) {
      throw new RangeError(`capacity must be a positive integer, got ${capacity}`);
    }
    this.data = new Float64Array(capacity);
  }

  get length(): number {
    return this.count;
  }

  push(value: number): void {
    const end = (this.start + this.count) % this.capacity;
    this.data[end] = value;
    if (this.count < this.capacity) this.count += 1;
    else this.start = (this.start + 1) % this.capacity;
  }

  /** The i-th oldest value (0 = oldest). */
  at(i: number): number {
    if (i < 0 || i >= this.count) throw new RangeError(`index ${i} out of [0, ${this.count})`);
    return this.data[(this.start + i) % this.capacity] as number;
  }

  last(): number | undefined {
    return this.count === 0 ? undefined : this.at(this.count - 1);
  }

  clear(): void {
    this.start = 0;
    this.count = 0;
  }

  /** Oldest first. */
  toArray(): number[] {
    const out = new Array<number>(this.count);
    for (let i = 0; i < this.count; i += 1) out[i] = this.data[(this.start + i) % this.capacity] as number;
    return out;
  }
}

// ---------------------------------------------------------------- plot series

/**
 * The plotted signals, in display units. Yaw rates are shown with `yawSign` (the
 * server's `hello.yaw_sign`: the sign of /ws and MyViz, > 0 turning right).
 */
export const SERIES = {
  theta: { unit: 'deg', from: (s: StateMessage) => radToDeg(s.theta) },
  theta_est: { unit: 'deg', from: (s: StateMessage) => radToDeg(s.theta_est) },
  v_m: { unit: 'cm/s', from: (s: StateMessage) => mpsToCmps(s.v_m) },
  vref: { unit: 'cm/s', from: (s: StateMessage) => mpsToCmps(s.vref) },
  xi: { unit: 'deg/s', from: (s: StateMessage, yawSign: number) => yawSign * radToDeg(s.xi) },
  xiref: { unit: 'deg/s', from: (s: StateMessage, yawSign: number) => yawSign * radToDeg(s.xiref) },
  V_RD: { unit: 'V', from: (s: StateMessage) => s.V_RD },
  V_RG: { unit: 'V', from: (s: StateMessage) => s.V_RG },
} as const;
export type SeriesName = keyof typeof SERIES;
export const SERIES_NAMES = Object.keys(SERIES) as SeriesName[];

/** Time histories of the plotted signals over a sliding window. */
export class PlotHistory {
  readonly t: RingBuffer;
  readonly series: Record<SeriesName, RingBuffer>;
  /** Sign of the yaw rates shown (the server's hello; 1 until it arrives). */
  yawSign = 1;

  /**
   * @param capacity samples kept (the server sends 50 per second)
   * @param window_s the plotted time span, s
   */
  constructor(
    capacity = 600,
    readonly window_s = 10,
  ) {
    this.t = new RingBuffer(capacity);
    this.series = {} as Record<SeriesName, RingBuffer>;
    for (const name of SERIES_NAMES) this.series[name] = new RingBuffer(capacity);
  }

  add(state: StateMessage): void {
    const last = this.t.last();
    // Simulated time going back means a reset, a restart or a replay: start afresh.
    if (last !== undefined && state.t < last) this.clear();
    this.t.push(state.t);
    for (const name of SERIES_NAMES) this.series[name].push(SERIES[name].from(state, this.yawSign));
  }

  clear(): void {
    this.t.clear();
    for (const name of SERIES_NAMES) this.series[name].clear();
  }

  /** Column arrays limited to the last `window_s` seconds: [t, ...series in `names` order]. */
  columns(names: readonly SeriesName[]): number[][] {
    const t = this.t.toArray();
    const tEnd = t.length > 0 ? (t[t.length - 1] as number) : 0;
    let first = 0;
    while (first < t.length && (t[first] as number) < tEnd - this.window_s) first += 1;
    return [t.slice(first), ...names.map((n) => this.series[n].toArray().slice(first))];
  }
}

/**
 * Time histories of the running program's /ws keys (`state.values`), for the plots of
 * its dashboard; cleared when the program changes or time goes back.
 */
export class ValueHistory {
  readonly t: RingBuffer;
  private readonly buffers = new Map<string, RingBuffer>();
  program: string | null = null;

  constructor(
    readonly capacity = 600,
    readonly window_s = 10,
  ) {
    this.t = new RingBuffer(capacity);
  }

  add(state: StateMessage): void {
    const last = this.t.last();
    if (state.program !== this.program || (last !== undefined && state.t < last)) {
      this.clear();
      this.program = state.program;
    }
    this.t.push(state.t);
    for (const [key, value] of Object.entries(state.values)) {
      let buffer = this.buffers.get(key);
      if (buffer === undefined) {
        buffer = new RingBuffer(this.capacity);
        // A key appearing late is padded so that every column has the time's length.
        for (let i = 1; i < this.t.length; i += 1) buffer.push(Number.NaN);
        this.buffers.set(key, buffer);
      }
      buffer.push(value);
    }
  }

  clear(): void {
    this.t.clear();
    this.buffers.clear();
  }

  /** [t, ...one column per key] over the last `window_s` s; NaN where a key is missing. */
  columns(keys: readonly string[]): number[][] {
    const t = this.t.toArray();
    const tEnd = t.length > 0 ? (t[t.length - 1] as number) : 0;
    let first = 0;
    while (first < t.length && (t[first] as number) < tEnd - this.window_s) first += 1;
    const cols = keys.map((key) => {
      const buffer = this.buffers.get(key);
      return buffer === undefined ? t.map(() => Number.NaN) : buffer.toArray();
    });
    return [t.slice(first), ...cols.map((c) => c.slice(first))];
  }
}

// ---------------------------------------------------------------- path on the floor

/** Recent floor positions (world x, y in m), thinned to one point per `spacing` metres. */
export class PathHistory {
  readonly x: RingBuffer;
  readonly y: RingBuffer;

  constructor(
    capacity = 2000,
    readonly spacing = 0.01,
  ) {
    this.x = new RingBuffer(capacity);
    this.y = new RingBuffer(capacity);
  }

  add(x: number, y: number): void {
    const lx = this.x.last();
    const ly = this.y.last();
    if (lx !== undefined && ly !== undefined && Math.hypot(x - lx, y - ly) < this.spacing) return;
    this.x.push(x);
    this.y.push(y);
  }

  clear(): void {
    this.x.clear();
    this.y.clear();
  }

  get length(): number {
    return this.x.length;
  }
}

// ---------------------------------------------------------------- the store

/** What end-to-end tests read as `window.__geeros`. */
export interface CockpitSnapshot {
  readonly state: Readonly<StateMessage> | null;
  readonly connected: boolean;
  readonly lastEvent: Readonly<EventMessage> | null;
  /** max |theta| (rad) over the states received since the last start. */
  readonly maxAbsTheta: number;
}

/** Everything the cockpit knows; the view reads it, the connection feeds it. */
export class CockpitStore {
  hello: HelloMessage | null = null;
  state: StateMessage | null = null;
  connected = false;
  lastEvent: EventMessage | null = null;
  maxAbsTheta = 0;
  readonly plots: PlotHistory;
  readonly path: PathHistory;
  readonly values = new ValueHistory();

  constructor(plots = new PlotHistory(), path = new PathHistory()) {
    this.plots = plots;
    this.path = path;
  }

  /** Sign of the yaw rates shown (/ws and MyViz's), from the hello. */
  get yawSign(): number {
    return this.hello?.yaw_sign ?? 1;
  }

  setConnected(connected: boolean): void {
    this.connected = connected;
  }

  onHello(hello: HelloMessage): void {
    this.hello = hello;
    this.plots.yawSign = hello.yaw_sign;
  }

  onState(state: StateMessage): void {
    const previous = this.state;
    if (previous !== null && state.t < previous.t) this.path.clear();
    this.state = state;
    this.maxAbsTheta = Math.max(this.maxAbsTheta, Math.abs(state.theta));
    this.plots.add(state);
    this.values.add(state);
    this.path.add(state.x_m, state.y_m);
  }

  onEvent(event: EventMessage): void {
    this.lastEvent = event;
    if (event.name === 'start') this.markStart();
    if (event.name === 'reset') {
      this.path.clear();
      this.plots.clear();
      this.values.clear();
    }
  }

  /** Restart the max |theta| record (the user pressed start, or the server said so). */
  markStart(): void {
    this.maxAbsTheta = 0;
  }

  snapshot(): CockpitSnapshot {
    return Object.freeze({
      state:
        this.state === null
          ? null
          : Object.freeze({
              ...this.state,
              gains: Object.freeze({ ...this.state.gains }),
              values: Object.freeze({ ...this.state.values }),
            }),
      connected: this.connected,
      lastEvent: this.lastEvent === null ? null : Object.freeze({ ...this.lastEvent }),
      maxAbsTheta: this.maxAbsTheta,
    });
  }
}
