/**
 * three.js view of the robot: body tilting about the axle, two turning wheels, the
 * floor grid, the path drawn on the floor, a camera that follows the robot (drag to
 * turn around it, wheel to zoom).
 *
 * Geometry and signs come from pose.ts; this file only draws.
 */

import * as THREE from 'three';
import { BODY_HEIGHT, DEFAULT_GEOMETRY, TRACK_WIDTH, WHEEL_RADIUS, robotPose, worldToThree, type Geometry } from './pose';
import type { StateMessage } from './protocol';
import type { PathHistory } from './state';

const GRID_SIZE = 12; // m
const GRID_CELL = 0.25; // m
const PATH_LIFT = 0.002; // m, keeps the path line above the floor

export class RobotScene {
  readonly renderer: THREE.WebGLRenderer;
  private readonly scene = new THREE.Scene();
  private readonly camera: THREE.PerspectiveCamera;
  private readonly robot = new THREE.Group();
  private readonly body = new THREE.Group();
  private readonly rightWheel = new THREE.Group();
  private readonly leftWheel = new THREE.Group();
  private readonly grid: THREE.Group;
  private readonly pathLine: THREE.Line;
  private readonly pathPositions: Float32Array;
  private readonly target = new THREE.Vector3();
  private azimuth = 1.95; // rad, camera bearing around the robot: behind and to its right, so tilt shows side-on
  private elevation = 0.42; // rad above the horizon
  private distance = 1.25; // m
  private readonly resizeObserver: ResizeObserver;

  /** @throws Error when WebGL is unavailable (the caller shows a notice instead). */
  constructor(
    private readonly container: HTMLElement,
    pathCapacity: number,
  ) {
    this.renderer = new THREE.WebGLRenderer({ antialias: true, preserveDrawingBuffer: true });
    this.renderer.setPixelRatio(Math.min(2, window.devicePixelRatio || 1));
    this.renderer.domElement.setAttribute('data-testid', 'scene-canvas');
    container.appendChild(this.renderer.domElement);

    this.scene.background = new THREE.Color(0xe8eef5);
    this.scene.fog = new THREE.Fog(0xe8eef5, 4, 9);
    this.camera = new THREE.PerspectiveCamera(45, 1, 0.02, 50);

    this.scene.add(new THREE.HemisphereLight(0xffffff, 0x8899aa, 1.6));
    const sun = new THREE.DirectionalLight(0xffffff, 1.6);
    sun.position.set(2, 4, 1.5);
    this.scene.add(sun);

    // Floor and grid; the grid jumps by whole cells to follow the robot, so it looks endless.
    const floor = new THREE.Mesh(
      new THREE.PlaneGeometry(60, 60),
        new THREE.MeshLambertMaterial({ color: 0xf7f9fb, depthWrite: false }),
    );
    // Drawn first and without depth: nothing is below the floor, and the grid and the path
    // just above it must not z-fight with it (software WebGL may have a 16-bit depth buffer).
    floor.renderOrder = -1;
    floor.rotation.x = -Math.PI / 2;
    this.scene.add(floor);
    this.grid = makeGrid();
    this.grid.position.y = 0.001;
    this.scene.add(this.grid);
    this.scene.add(makeAxes());

    // Path of recent positions.
    this.pathPositions = new Float32Array(pathCapacity * 3);
    const pathGeometry = new THREE.BufferGeometry();
    pathGeometry.setAttribute('position', new THREE.BufferAttribute(this.pathPositions, 3));
    pathGeometry.setDrawRange(0, 0);
    this.pathLine = new THREE.Line(pathGeometry, new THREE.LineBasicMaterial({ color: 0xe0662b }));
    this.pathLine.frustumCulled = false;
    this.scene.add(this.pathLine);

    this.buildRobot();
    this.scene.add(this.robot);

    this.attachCameraControls(this.renderer.domElement);
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
    this.resize();
  }

  private buildRobot(): void {
    const bodyMaterial = new THREE.MeshStandardMaterial({ color: 0x2f6db5, roughness: 0.55, metalness: 0.1 });
    const boardMaterial = new THREE.MeshStandardMaterial({ color: 0x1f7a4d, roughness: 0.7 });
    const darkMaterial = new THREE.MeshStandardMaterial({ color: 0x26303b, roughness: 0.8 });
    const frontMaterial = new THREE.MeshStandardMaterial({ color: 0xf2a516, roughness: 0.5 });

    // Body: a box standing on the axle (drawn from the axle up to BODY_HEIGHT).
    const depth = 0.07;
    const width = TRACK_WIDTH - 0.035;
    const box = new THREE.Mesh(new THREE.BoxGeometry(depth, BODY_HEIGHT, width), bodyMaterial);
    box.position.y = BODY_HEIGHT / 2;
    this.body.add(box);
    // Electronics board on top and a marker on the front face (+X: forward).
    const board = new THREE.Mesh(new THREE.BoxGeometry(depth + 0.01, 0.008, width + 0.01), boardMaterial);
    board.position.y = BODY_HEIGHT + 0.004;
    this.body.add(board);
    const front = new THREE.Mesh(new THREE.BoxGeometry(0.006, 0.05, width * 0.6), frontMaterial);
    front.position.set(depth / 2 + 0.003, BODY_HEIGHT * 0.72, 0);
    this.body.add(front);
    const motors = new THREE.Mesh(
      new THREE.CylinderGeometry(0.014, 0.014, TRACK_WIDTH - 0.02, 16).rotateX(Math.PI / 2),
      darkMaterial,
    );
    this.body.add(motors);
    this.robot.add(this.body);

    const pose = robotPose({ x_m: 0, y_m: 0, psi: 0, theta: 0, theta_m: 0 });
    for (const [wheel, offset] of [
      [this.rightWheel, pose.rightWheelOffset],
      [this.leftWheel, pose.leftWheelOffset],
    ] as const) {
      const tyre = new THREE.Mesh(
        new THREE.CylinderGeometry(WHEEL_RADIUS, WHEEL_RADIUS, 0.02, 40).rotateX(Math.PI / 2),
        darkMaterial,
      );
      wheel.add(tyre);
      // Spokes make the rotation visible.
      for (const angle of [0, Math.PI / 3, (2 * Math.PI) / 3]) {
        const spoke = new THREE.Mesh(new THREE.BoxGeometry(WHEEL_RADIUS * 1.7, 0.01, 0.022), frontMaterial);
        spoke.rotation.z = angle;
        wheel.add(spoke);
      }
      wheel.position.z = offset;
      this.robot.add(wheel);
    }
  }

  private attachCameraControls(canvas: HTMLCanvasElement): void {
    let dragging: { x: number; y: number; id: number } | null = null;
    canvas.addEventListener('pointerdown', (ev) => {
      dragging = { x: ev.clientX, y: ev.clientY, id: ev.pointerId };
      canvas.setPointerCapture(ev.pointerId);
    });
    canvas.addEventListener('pointermove', (ev) => {
      if (dragging === null || dragging.id !== ev.pointerId) return;
      this.azimuth -= (ev.clientX - dragging.x) * 0.008;
      this.elevation = clamp(this.elevation + (ev.clientY - dragging.y) * 0.006, 0.05, 1.45);
      dragging = { x: ev.clientX, y: ev.clientY, id: ev.pointerId };
    });
    const stop = (): void => {
      dragging = null;
    };
    canvas.addEventListener('pointerup', stop);
    canvas.addEventListener('pointercancel', stop);
    canvas.addEventListener(
      'wheel',
      (ev) => {
        ev.preventDefault();
        this.distance = clamp(this.distance * Math.exp(ev.deltaY * 0.001), 0.4, 6);
      },
      { passive: false },
    );
  }

  private resize(): void {
    const width = Math.max(1, this.container.clientWidth);
    const height = Math.max(1, this.container.clientHeight);
    this.renderer.setSize(width, height, false);
    this.renderer.domElement.style.width = '100%';
    this.renderer.domElement.style.height = '100%';
    this.camera.aspect = width / height;
    this.camera.updateProjectionMatrix();
  }

  /** Draw one frame for the latest state (or the robot at rest before the first one). */
  render(state: StateMessage | null, path: PathHistory, geometry: Geometry = DEFAULT_GEOMETRY): void {
    const pose = robotPose(state ?? { x_m: 0, y_m: 0, psi: 0, theta: 0, theta_m: 0 }, geometry);
    // The running robot's geometry: wheels at +-W/2, scaled to its radius.
    const k = geometry.R / WHEEL_RADIUS;
    this.rightWheel.position.z = pose.rightWheelOffset;
    this.leftWheel.position.z = pose.leftWheelOffset;
    this.rightWheel.scale.set(k, k, 1);
    this.leftWheel.scale.set(k, k, 1);
    this.robot.position.set(...pose.axle);
    this.robot.rotation.y = pose.headingY;
    this.body.rotation.z = pose.bodyZ;
    this.rightWheel.rotation.z = pose.rightWheelZ;
    this.leftWheel.rotation.z = pose.leftWheelZ;

    this.grid.position.x = Math.round(pose.axle[0] / GRID_CELL) * GRID_CELL;
    this.grid.position.z = Math.round(pose.axle[2] / GRID_CELL) * GRID_CELL;

    const n = Math.min(path.length, this.pathPositions.length / 3);
    for (let i = 0; i < n; i += 1) {
      const p = worldToThree(path.x.at(i), path.y.at(i), PATH_LIFT);
      this.pathPositions[3 * i] = p[0];
      this.pathPositions[3 * i + 1] = p[1];
      this.pathPositions[3 * i + 2] = p[2];
    }
    const line = this.pathLine.geometry;
    line.setDrawRange(0, n);
    (line.getAttribute('position') as THREE.BufferAttribute).needsUpdate = true;

    // Camera: smooth follow of a point a little above the axle.
    const goal = new THREE.Vector3(pose.axle[0], 0.12, pose.axle[2]);
    this.target.lerp(goal, this.target.distanceTo(goal) > 1 ? 1 : 0.15);
    const horizontal = this.distance * Math.cos(this.elevation);
    this.camera.position.set(
      this.target.x + horizontal * Math.cos(this.azimuth),
      this.target.y + this.distance * Math.sin(this.elevation),
      this.target.z + horizontal * Math.sin(this.azimuth),
    );
    this.camera.lookAt(this.target);
    this.renderer.render(this.scene, this.camera);
  }

  dispose(): void {
    this.resizeObserver.disconnect();
    this.renderer.dispose();
  }
}

/**
 * Floor grid of GRID_CELL squares, every metre darker. Built from cell-long segments
 * rather than full-length lines: some software WebGL rasterisers drop a long line whose
 * far end lies behind the camera.
 */
function makeGrid(): THREE.Group {
  const half = GRID_SIZE / 2;
  const n = Math.round(GRID_SIZE / GRID_CELL);
  const minor: number[] = [];
  const major: number[] = [];
  for (let i = 0; i <= n; i += 1) {
    const u = -half + i * GRID_CELL;
    const target = Math.abs(u - Math.round(u)) < 1e-9 ? major : minor;
    for (let j = 0; j < n; j += 1) {
      const a = -half + j * GRID_CELL;
      const b = a + GRID_CELL;
      target.push(u, 0, a, u, 0, b, a, 0, u, b, 0, u);
    }
  }
  const group = new THREE.Group();
  for (const [points, color] of [
    [minor, 0xcbd4df],
    [major, 0x93a2b5],
  ] as const) {
    const geometry = new THREE.BufferGeometry();
    geometry.setAttribute('position', new THREE.Float32BufferAttribute(points, 3));
    group.add(new THREE.LineSegments(geometry, new THREE.LineBasicMaterial({ color })));
  }
  return group;
}

/** Short world axes at the origin: x (forward at psi = 0) red, y (left) green. */
function makeAxes(): THREE.Group {
  const group = new THREE.Group();
  const axes: [number, number, number, number][] = [
    [1, 0, 0, 0xd63b3b],
    [0, 1, 0, 0x2e9e4f],
  ];
  for (const [x, y, z, color] of axes) {
    const end = worldToThree(0.3 * x, 0.3 * y, 0.3 * z);
    const geometry = new THREE.BufferGeometry().setFromPoints([
      new THREE.Vector3(0, 0.001, 0),
      new THREE.Vector3(end[0], end[1] + 0.001, end[2]),
    ]);
    group.add(new THREE.Line(geometry, new THREE.LineBasicMaterial({ color })));
  }
  return group;
}

function clamp(value: number, lo: number, hi: number): number {
  return Math.min(hi, Math.max(lo, value));
}
