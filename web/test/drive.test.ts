// Drive inputs -> set-points, with MyViz's joypad ranges: -50..50 cm/s, +-180 deg/s
// (shared/reference/geeros-robot.md); xiref > 0 turns left (docs/architecture.md).
import { describe, expect, it } from 'vitest';
import {
  DriveScheduler,
  KeyboardDrive,
  V_MAX_CMS,
  XI_MAX_DEGS,
  ZERO,
  applyDeadzone,
  combine,
  gamepadToSetpoint,
  joypadToSetpoint,
  pixelsToJoypad,
} from '../src/drive';
import { driveMessage } from '../src/protocol';

describe('ranges', () => {
  it('match the dashboard joypad and stay inside the protocol limits', () => {
    expect(V_MAX_CMS).toBe(50);
    expect(XI_MAX_DEGS).toBe(180);
    // Every set-point the mapping can give is a valid drive message.
    for (let i = 0; i <= 40; i += 1) {
      for (let j = 0; j <= 40; j += 1) {
        const sp = joypadToSetpoint(-2 + i / 10, -2 + j / 10);
        expect(Math.abs(sp.vref)).toBeLessThanOrEqual(50);
        expect(Math.abs(sp.xiref)).toBeLessThanOrEqual(180);
        expect(() => driveMessage(sp.vref, sp.xiref)).not.toThrow();
      }
    }
  });
});

describe('on-screen joypad', () => {
  it('maps the rim to full scale with the sign conventions', () => {
    expect(joypadToSetpoint(0, 1)).toEqual({ vref: 50, xiref: 0 });
    expect(joypadToSetpoint(0, -1)).toEqual({ vref: -50, xiref: 0 });
    expect(joypadToSetpoint(1, 0)).toEqual({ vref: 0, xiref: -180 }); // right: turn right, psi decreasing
    expect(joypadToSetpoint(-1, 0)).toEqual({ vref: 0, xiref: 180 });
    expect(joypadToSetpoint(0, 0)).toEqual(ZERO);
    expect(joypadToSetpoint(0, 0.5).vref).toBeCloseTo(25, 12);
  });

  it('keeps the knob inside the disc', () => {
    const sp = joypadToSetpoint(3, 4); // radius 5 -> (0.6, 0.8)
    expect(sp.vref).toBeCloseTo(40, 12);
    expect(sp.xiref).toBeCloseTo(-108, 12);
    expect(joypadToSetpoint(Number.NaN, 0)).toEqual(ZERO);
  });

  it('converts pixels with screen y downwards', () => {
    expect(pixelsToJoypad(0, -65, 65)).toEqual({ nx: 0, ny: 1 });
    expect(pixelsToJoypad(130, 0, 65)).toEqual({ nx: 1, ny: 0 });
    expect(pixelsToJoypad(10, 10, 0)).toEqual({ nx: 0, ny: 0 });
  });
});

describe('keyboard', () => {
  it('arrows give full scale, opposite keys cancel, release returns to zero', () => {
    const kb = new KeyboardDrive();
    expect(kb.setpoint()).toEqual(ZERO);
    expect(kb.press('ArrowUp')).toBe(true);
    expect(kb.setpoint()).toEqual({ vref: 50, xiref: 0 });
    kb.press('ArrowLeft');
    expect(kb.setpoint()).toEqual({ vref: 50, xiref: 180 });
    kb.press('ArrowRight');
    expect(kb.setpoint()).toEqual({ vref: 50, xiref: 0 });
    kb.release('ArrowLeft');
    expect(kb.setpoint()).toEqual({ vref: 50, xiref: -180 });
    kb.release('ArrowUp');
    kb.press('ArrowDown');
    expect(kb.setpoint()).toEqual({ vref: -50, xiref: -180 });
    kb.release('ArrowDown');
    kb.release('ArrowRight');
    expect(kb.active).toBe(false);
    expect(kb.setpoint()).toEqual(ZERO);
    expect(kb.press('a')).toBe(false);
    kb.press('ArrowUp');
    kb.releaseAll();
    expect(kb.setpoint()).toEqual(ZERO);
  });
});

describe('gamepad', () => {
  it('dead zone, rescaling and stick axes (y down on the standard mapping)', () => {
    expect(applyDeadzone(0.1)).toBe(0);
    expect(applyDeadzone(-0.15)).toBe(0);
    expect(applyDeadzone(1)).toBe(1);
    expect(applyDeadzone(-1)).toBe(-1);
    expect(applyDeadzone(2)).toBe(1);
    expect(applyDeadzone(0.575)).toBeCloseTo(0.5, 12);
    expect(gamepadToSetpoint([0, -1])).toEqual({ vref: 50, xiref: 0 });
    expect(gamepadToSetpoint([1, 0])).toEqual({ vref: 0, xiref: -180 });
    expect(gamepadToSetpoint([0.05, 0.08])).toEqual(ZERO);
    expect(gamepadToSetpoint([])).toEqual(ZERO);
  });
});

describe('combining and scheduling', () => {
  it('joypad beats keyboard beats gamepad; nothing active gives zero', () => {
    const a = { vref: 10, xiref: 0 };
    const b = { vref: 20, xiref: 0 };
    const c = { vref: 30, xiref: 0 };
    expect(combine({ joypad: a, keyboard: b, gamepad: c })).toEqual({ setpoint: a, active: true });
    expect(combine({ joypad: null, keyboard: b, gamepad: c })).toEqual({ setpoint: b, active: true });
    expect(combine({ joypad: ZERO, keyboard: null, gamepad: c })).toEqual({ setpoint: c, active: true });
    expect(combine({ joypad: null, keyboard: null, gamepad: null })).toEqual({ setpoint: ZERO, active: false });
  });

  it('sends every 100 ms, and at once (rate-limited to 20 ms) on a change', () => {
    const s = new DriveScheduler();
    expect(s.poll(ZERO, 0)).toEqual(ZERO);
    expect(s.poll(ZERO, 50)).toBeNull();
    expect(s.poll(ZERO, 100)).toEqual(ZERO); // keep-alive zeros, like MyViz
    const up = { vref: 50, xiref: 0 };
    expect(s.poll(up, 110)).toBeNull(); // too soon after the last send
    expect(s.poll(up, 121)).toEqual(up); // the change goes out at once
    expect(s.poll(up, 200)).toBeNull();
    expect(s.poll(up, 221)).toEqual(up);
    expect(s.poll(ZERO, 250)).toEqual(ZERO); // release: stop now
    s.reset();
    expect(s.poll(ZERO, 251)).toEqual(ZERO);
  });
});
