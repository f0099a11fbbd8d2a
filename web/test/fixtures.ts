/** Well-formed server messages, as docs/protocol.md describes them. */
export function goodState(overrides: Record<string, unknown> = {}): Record<string, unknown> {
  return {
    v: 1,
    type: 'state',
    t: 1.25,
    x_m: 0.1,
    y_m: -0.02,
    psi: 0.05,
    theta_m: 2.2,
    theta: 0.01,
    v_m: 0.12,
    omega: -0.03,
    xi: 0.02,
    theta_est: 0.012,
    vref: 0.2,
    xiref: 0,
    V_RD: 1.5,
    V_RG: 1.4,
    running: true,
    fallen: false,
    paused: false,
    replaying: false,
    recording: false,
    missed: 0,
    ticks: 125,
    gains: { Kp2: 1, Ki2: 1, Kpxi2: 1, Kixi2: 1 },
    controller: 'stock',
    preset: 'document',
    program: 'geeros',
    values: { Temps: 1.25, 'Vitesse de rotation': -1.15 },
    ...overrides,
  };
}

export function goodHello(overrides: Record<string, unknown> = {}): Record<string, unknown> {
  return {
    v: 1,
    type: 'hello',
    server: 'geeros',
    version: '0.1.0',
    controllers: ['stock', 'lqr'],
    presets: ['document', 'program', 'manual'],
    scenarios: ['push'],
    controller: 'stock',
    preset: 'document',
    programs: ['tension', 'vitesse', 'geeros', 'boules', 'angle'],
    program: 'geeros',
    geometry: { W: 0.17, R: 0.045 },
    yaw_sign: -1,
    ...overrides,
  };
}
