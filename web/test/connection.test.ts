import { describe, expect, it } from 'vitest';
import { reconnectDelayMs, twinUrl } from '../src/connection';

describe('connection', () => {
  it('targets /twin on the page host, wss under https', () => {
    expect(twinUrl({ protocol: 'http:', host: '127.0.0.1:9090' })).toBe('ws://127.0.0.1:9090/twin');
    expect(twinUrl({ protocol: 'https:', host: 'twin.example' })).toBe('wss://twin.example/twin');
  });

  it('backs off 0.5, 1, 2, 4 s then stays at 5 s', () => {
    expect([0, 1, 2, 3, 4, 10].map(reconnectDelayMs)).toEqual([500, 1000, 2000, 4000, 5000, 5000]);
  });
});
