// World frame (x forward, y left, z up) -> three.js (Y up); signs of docs/architecture.md.
import { describe, expect, it } from 'vitest';
import { BODY_HEIGHT, TRACK_WIDTH, WHEEL_RADIUS, applyPose, robotPose, wheelAngles, worldToThree } from '../src/pose';

const rest = { x_m: 0, y_m: 0, psi: 0, theta: 0, theta_m: 0 };

describe('frames', () => {
  it('maps x to X, z (up) to Y and y (left) to -Z', () => {
    expect(worldToThree(1, 0, 0)).toEqual([1, 0, 0]);
    expect(worldToThree(0, 0, 1)).toEqual([0, 1, 0]);
    expect(worldToThree(0, 1, 0)).toEqual([0, 0, -1]);
  });

  it('puts the axle at wheel height above the floor position', () => {
    expect(robotPose({ ...rest, x_m: 2, y_m: 0.5 }).axle).toEqual([2, WHEEL_RADIUS, -0.5]);
  });
});

describe('robot pose', () => {
  it('positive theta tilts the top of the body forward', () => {
    const pose = robotPose({ ...rest, theta: 0.3 });
    const top = applyPose([0, BODY_HEIGHT, 0], pose.headingY, pose.bodyZ);
    expect(top[0]).toBeCloseTo(BODY_HEIGHT * Math.sin(0.3), 12); // forward = +X at psi = 0
    expect(top[1]).toBeCloseTo(BODY_HEIGHT * Math.cos(0.3), 12);
  });

  it('positive psi turns the nose to the left (counter-clockwise from above)', () => {
    const pose = robotPose({ ...rest, psi: Math.PI / 2 });
    const nose = applyPose([1, 0, 0], pose.headingY, pose.bodyZ);
    // Nose towards world +y, i.e. three.js -Z.
    expect(nose[0]).toBeCloseTo(0, 12);
    expect(nose[2]).toBeCloseTo(-1, 12);
  });

  it('forward tilt at psi = pi/2 leans towards world +y', () => {
    const pose = robotPose({ ...rest, psi: Math.PI / 2, theta: 0.2 });
    const top = applyPose([0, BODY_HEIGHT, 0], pose.headingY, pose.bodyZ);
    expect(top[2]).toBeCloseTo(-BODY_HEIGHT * Math.sin(0.2), 12);
  });

  it('puts the right wheel at world y = -W/2', () => {
    const pose = robotPose(rest);
    expect(pose.rightWheelOffset).toBe(TRACK_WIDTH / 2); // local Z = -y
    expect(pose.leftWheelOffset).toBe(-TRACK_WIDTH / 2);
  });

  it('wheel angles: right = theta_m + W psi / (2R), left = theta_m - W psi / (2R)', () => {
    const w = wheelAngles(1, 0.5);
    expect(w.right).toBeCloseTo(1 + (0.17 * 0.5) / 0.09, 12);
    expect(w.left).toBeCloseTo(1 - (0.17 * 0.5) / 0.09, 12);
    // A wheel rolling forward: its top point moves forward (+X).
    const pose = robotPose({ ...rest, theta_m: 0.1 });
    const top = applyPose([0, WHEEL_RADIUS, 0], 0, pose.rightWheelZ);
    expect(top[0]).toBeGreaterThan(0);
  });
});

describe('geometry from the server', () => {
  it('puts the wheels at +-W/2 and the axle at R of the running robot', () => {
    const pose = robotPose(rest, { W: 0.14, R: 0.05 });
    expect(pose.rightWheelOffset).toBeCloseTo(0.07, 15);
    expect(pose.leftWheelOffset).toBeCloseTo(-0.07, 15);
    expect(pose.axle[1]).toBe(0.05);
    // Turning in place by psi: each wheel rolls W psi / (2 R).
    const turn = robotPose({ ...rest, psi: 1 }, { W: 0.14, R: 0.05 });
    expect(turn.rightWheelZ).toBeCloseTo(-0.14 / 0.1, 12);
  });
});
