/**
 * Robot geometry and the map from the twin's world frame to three.js's frame.
 *
 * World (docs/architecture.md): x forward at psi = 0, y to the left, z up; psi > 0 turns
 * left (counter-clockwise seen from above); theta > 0 tilts the body forward.
 * three.js is Y-up: X = x, Y = z, Z = -y (right-handed both ways: x * y = z maps to
 * X * (-Z) = Y).
 *
 * No DOM and no three.js here, so that the signs are unit-tested (test/pose.test.ts).
 */

/** Wheel radius, m (90 mm wheels), until the server's hello gives the running robot's. */
export const WHEEL_RADIUS = 0.045;
/** Distance between the wheels, m (the equations document's W, eq. 56), until the hello. */
export const TRACK_WIDTH = 0.17;

/** The robot's geometry the view draws (the server's `hello.geometry`). */
export interface Geometry {
  readonly W: number;
  readonly R: number;
}
export const DEFAULT_GEOMETRY: Geometry = { W: TRACK_WIDTH, R: WHEEL_RADIUS };
/** Height of the drawn body above the axle, m. */
export const BODY_HEIGHT = 0.2;

export type Vec3 = readonly [number, number, number];

/** World (x forward, y left, z up) -> three.js (X, Y up, Z). */
export function worldToThree(x: number, y: number, z: number): Vec3 {
  return [x, z, y === 0 ? 0 : -y];
}

export interface RobotPose {
  /** The axle's centre in three.js coordinates, m. */
  readonly axle: Vec3;
  /** Rotation of the robot about three.js's Y axis, rad (= psi). */
  readonly headingY: number;
  /** Rotation of the body about the robot's local Z axis, rad (= -theta: forward tilt). */
  readonly bodyZ: number;
  /** Rotations of the right and left wheels about the local Z axis, rad. */
  readonly rightWheelZ: number;
  readonly leftWheelZ: number;
  /** Lateral offsets of the right and left wheels along the local Z axis, m. */
  readonly rightWheelOffset: number;
  readonly leftWheelOffset: number;
}

/**
 * Wheel angles from the mean wheel angle and the heading:
 * right = theta_m + W psi / (2R), left = theta_m - W psi / (2R).
 */
export function wheelAngles(theta_m: number, psi: number, W = TRACK_WIDTH, R = WHEEL_RADIUS): { right: number; left: number } {
  const d = (W * psi) / (2 * R);
  return { right: theta_m + d, left: theta_m - d };
}

/**
 * Where to draw the robot for one state.
 *
 * In the robot's local three.js frame, forward is +X, up is +Y and left is -Z. A
 * rotation by a about Z sends +Y towards -X, so a forward tilt theta is a rotation by
 * -theta, and a wheel rolling forward by angle phi turns by -phi.
 */
export function robotPose(
  s: { x_m: number; y_m: number; psi: number; theta: number; theta_m: number },
  geometry: Geometry = DEFAULT_GEOMETRY,
): RobotPose {
  const { W, R } = geometry;
  const wheels = wheelAngles(s.theta_m, s.psi, W, R);
  return {
    axle: worldToThree(s.x_m, s.y_m, R),
    headingY: s.psi,
    bodyZ: -s.theta,
    rightWheelZ: -wheels.right,
    leftWheelZ: -wheels.left,
    // The right wheel (RD) sits at world y = -W/2, i.e. local Z = +W/2.
    rightWheelOffset: W / 2,
    leftWheelOffset: -W / 2,
  };
}

/**
 * Rotate a local three.js vector by the robot's heading and body tilt (as three.js
 * would, Y then Z, intrinsic): used by the tests to check where the body top ends up.
 */
export function applyPose(local: Vec3, headingY: number, bodyZ: number): Vec3 {
  const [x0, y0, z0] = local;
  // about Z by bodyZ
  const cz = Math.cos(bodyZ);
  const sz = Math.sin(bodyZ);
  const x1 = cz * x0 - sz * y0;
  const y1 = sz * x0 + cz * y0;
  const z1 = z0;
  // about Y by headingY
  const cy = Math.cos(headingY);
  const sy = Math.sin(headingY);
  return [cy * x1 + sy * z1, y1, -sy * x1 + cy * z1];
}
