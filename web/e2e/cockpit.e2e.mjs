#!/usr/bin/env node
// End-to-end check of the cockpit in headless Chromium (Debian's /usr/bin/chromium,
// driven by playwright-core; no browser is ever downloaded).
//
//   node web/e2e/cockpit.e2e.mjs --url http://127.0.0.1:PORT/ --screenshot PATH
//        [--chromium /usr/bin/chromium] [--timeout 60]
//
// Opens the cockpit, waits for the /twin connection and a state, clicks start, holds
// ArrowUp for 2 s and checks that the robot drives (v_m > 0.05 m/s) without falling
// (|theta| < 0.5 rad throughout), releases, pushes it forward, waits 3 s, checks it
// recovered (not fallen, |theta| < 0.1 rad). Then it switches program with the page's
// program select and drives each lab program with its own controls (after the
// program's 5 s start-up wait): tension (offset 2 V: the right wheel turns at K * 2 V),
// vitesse (offset 5 rad/s: the wheel follows), boules (vref 20 cm/s: 0.2 m/s measured),
// angle (start, psiref 20 deg: Angle reaches it), checking the program's plots are shown.
// It saves a screenshot and prints one JSON summary line. Exit 0 on success, 1 on
// failure (message on stderr), with a hard overall timeout.

import { existsSync, mkdtempSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { chromium } from 'playwright-core';

const CHROMIUM_ARGS = [
  '--headless=new',
  '--no-sandbox',
  '--disable-gpu',
  '--disable-quic',
  '--no-first-run',
  '--disable-background-networking',
  '--disable-component-update',
  '--disable-sync',
];

// Thresholds of the check (the brief's acceptance criteria).
const MIN_DRIVE_SPEED = 0.05; // m/s reached while ArrowUp is held
const MAX_THETA_DRIVING = 0.5; // rad, |theta| bound while driving
const MAX_THETA_RECOVERED = 0.1; // rad, |theta| 3 s after the push
const HOLD_MS = 2000;
const RECOVERY_MS = 3000;

function parseArgs(argv) {
  const opts = { url: null, screenshot: null, chromium: '/usr/bin/chromium', timeout: 120 };
  for (let i = 0; i < argv.length; i += 1) {
    const key = argv[i];
    const value = argv[i + 1];
    if (key === '--url') opts.url = value;
    else if (key === '--screenshot') opts.screenshot = value;
    else if (key === '--chromium') opts.chromium = value;
    else if (key === '--timeout') opts.timeout = Number(value);
    else if (key === '--help' || key === '-h') {
      console.log('usage: node cockpit.e2e.mjs --url URL --screenshot PATH [--chromium PATH] [--timeout S]');
      process.exit(0);
    } else throw new Error(`unknown argument ${key}`);
    i += 1;
  }
  if (!opts.url) throw new Error('--url is required');
  if (!opts.screenshot) throw new Error('--screenshot is required');
  if (!(opts.timeout > 0)) throw new Error('--timeout must be a positive number of seconds');
  return opts;
}

class CheckFailed extends Error {}

// The lab programs and what their dashboards' controls must do (docs/labs.md):
// tension 2 V -> omegaDroit = K * 2 V = 5.5 rad/s (document preset); the others reach
// their set-points.
const LABS = [
  { name: 'tension', control: 'offset', value: 2, key: 'omegaDroit', target: 5.5, tol: 0.4 },
  { name: 'vitesse', control: 'offset', value: 5, key: 'omegaDroit', target: 5, tol: 0.4 },
  { name: 'boules', control: 'vref', value: 20, key: 'Vitesse longitudinale', target: 0.2, tol: 0.03 },
  { name: 'angle', control: 'psiref', value: 20, key: 'Angle', target: 20, tol: 1.5, start: true },
];

function check(condition, message) {
  if (!condition) throw new CheckFailed(message);
}

const snapshot = (page) => page.evaluate(() => window.__geeros);

async function run(opts, summary, cleanup) {
  if (!existsSync(opts.chromium)) {
    throw new CheckFailed(`chromium not found at ${opts.chromium} (apt-get install chromium)`);
  }
  const userDataDir = mkdtempSync(join(tmpdir(), 'geeros-e2e-'));
  cleanup.push(() => rmSync(userDataDir, { recursive: true, force: true }));
  const context = await chromium.launchPersistentContext(userDataDir, {
    executablePath: opts.chromium,
    headless: true,
    args: CHROMIUM_ARGS,
    viewport: { width: 1440, height: 900 },
    locale: 'en-GB',
  });
  cleanup.unshift(() => context.close());
  const page = context.pages()[0] ?? (await context.newPage());
  const consoleErrors = [];
  page.on('console', (msg) => {
    if (msg.type() === 'error') consoleErrors.push(msg.text());
  });
  page.on('pageerror', (err) => consoleErrors.push(String(err)));

  await page.goto(opts.url, { waitUntil: 'load', timeout: 15000 }).catch((err) => {
    throw new CheckFailed(`cannot open ${opts.url}: ${String(err.message).split('\n')[0]}`);
  });
  await page
    .waitForFunction(() => window.__geeros?.connected === true && window.__geeros.state !== null, null, {
      timeout: 15000,
    })
    .catch(() => {
      throw new CheckFailed(`no connection or no state from ${opts.url} within 15 s`);
    });
  const first = await snapshot(page);
  summary.controller = first.state.controller;
  summary.preset = first.state.preset;

  // Start ("lift") and wait until control runs.
  await page.getByTestId('start').click();
  await page
    .waitForFunction(() => window.__geeros.state?.running === true && !window.__geeros.state.fallen, null, {
      timeout: 5000,
    })
    .catch(() => {
      throw new CheckFailed('the robot is not running 5 s after clicking start');
    });
  await page.waitForTimeout(500); // let it settle after the lift
  const started = await snapshot(page);
  check(Math.abs(started.state.theta) < MAX_THETA_DRIVING, `|theta| = ${started.state.theta} rad after start`);

  // Drive forward: hold ArrowUp for 2 s. The key goes to the page body, not to a control.
  await page.locator('body').focus();
  await page.evaluate(() => document.activeElement instanceof HTMLElement && document.activeElement.blur());
  await page.keyboard.down('ArrowUp');
  let vMax = -Infinity;
  const t0 = Date.now();
  while (Date.now() - t0 < HOLD_MS) {
    await page.waitForTimeout(100);
    const s = await snapshot(page);
    vMax = Math.max(vMax, s.state.v_m);
    check(!s.state.fallen, `the robot fell while driving (t = ${s.state.t} s)`);
  }
  const driving = await snapshot(page);
  await page.keyboard.up('ArrowUp');
  summary.vMaxDriving = vMax;
  summary.vrefDriving = driving.state.vref;
  summary.maxAbsThetaDriving = driving.maxAbsTheta;
  check(driving.state.vref > 0, `the speed set-point did not follow ArrowUp (vref = ${driving.state.vref} m/s)`);
  check(vMax > MIN_DRIVE_SPEED, `v_m only reached ${vMax.toFixed(4)} m/s with ArrowUp held (needs > ${MIN_DRIVE_SPEED})`);
  check(!driving.state.fallen, 'the robot fell while driving');
  check(
    driving.maxAbsTheta < MAX_THETA_DRIVING,
    `|theta| reached ${driving.maxAbsTheta.toFixed(3)} rad while driving (limit ${MAX_THETA_DRIVING})`,
  );

  // Push it forward and check that it recovers.
  await page.getByTestId('push-forward').click();
  await page.waitForTimeout(RECOVERY_MS);
  const after = await snapshot(page);
  summary.thetaAfterPush = after.state.theta;
  summary.fallen = after.state.fallen;
  summary.missed = after.state.missed;
  summary.ticks = after.state.ticks;
  summary.t = after.state.t;
  check(!after.state.fallen, 'the robot fell after the forward push');
  check(after.state.running, 'control stopped after the forward push');
  check(
    Math.abs(after.state.theta) < MAX_THETA_RECOVERED,
    `|theta| = ${Math.abs(after.state.theta).toFixed(3)} rad ${RECOVERY_MS / 1000} s after the push (limit ${MAX_THETA_RECOVERED})`,
  );
  check(
    after.state.vref === 0,
    `the speed set-point did not return to zero after releasing ArrowUp (vref = ${after.state.vref} m/s)`,
  );

  // Every lab program, switched and driven from the page.
  summary.programs = {};
  for (const lab of LABS) {
    await page.getByTestId('program').selectOption(lab.name);
    await page
      .waitForFunction((name) => window.__geeros.state?.program === name, lab.name, { timeout: 10000 })
      .catch(() => {
        throw new CheckFailed(`the twin does not run ${lab.name} 10 s after choosing it`);
      });
    check(await page.getByTestId('program-plot-0').isVisible(), `${lab.name}: its plots are not shown`);
    // The start-up wait: Temps climbs to 5 s since the launch, then restarts near 0.
    const temps = (low, high) =>
      page.waitForFunction(
        ([lo, hi]) => {
          const t = window.__geeros.state?.values?.Temps;
          return t !== undefined && t >= lo && t < hi;
        },
        [low, high],
        { timeout: 12000 },
      );
    await temps(4.5, 6)
      .then(() => temps(0, 1))
      .catch(() => {
        throw new CheckFailed(`${lab.name}: the start-up wait did not end`);
      });
    if (lab.start) {
      await page.getByTestId('start').click();
      await page.waitForTimeout(500);
    }
    await page.getByTestId(`ctl-${lab.control}`).fill(String(lab.value));
    const reached = await page
      .waitForFunction(
        ([key, target, tol]) => Math.abs((window.__geeros.state?.values?.[key] ?? NaN) - target) < tol,
        [lab.key, lab.target, lab.tol],
        { timeout: 8000 },
      )
      .then(() => true)
      .catch(() => false);
    const s = await snapshot(page);
    summary.programs[lab.name] = s.state.values[lab.key];
    check(reached, `${lab.name}: ${lab.key} = ${s.state.values[lab.key]} did not reach ${lab.target} +- ${lab.tol}`);
  }

  // The page shows what it received.
  const missedText = (await page.getByTestId('missed').textContent())?.trim();
  check(/^\d+$/.test(missedText ?? ""), `the missed-deadline display shows "${missedText}"`);
  summary.webgl = await page.evaluate(() => document.querySelector('[data-testid="scene-canvas"]') !== null);
  summary.consoleErrors = consoleErrors.length;
  check(consoleErrors.length === 0, `errors in the page console: ${consoleErrors.join(' | ')}`);

  await page.screenshot({ path: opts.screenshot });
  summary.screenshot = opts.screenshot;
}

async function main() {
  let opts;
  try {
    opts = parseArgs(process.argv.slice(2));
  } catch (err) {
    console.error(`cockpit e2e: ${err.message}`);
    process.exit(2);
  }
  const summary = { ok: false, url: opts.url };
  const cleanup = [];
  const started = Date.now();
  const hardTimeout = setTimeout(() => {
    summary.error = `hard timeout of ${opts.timeout} s reached`;
    console.log(JSON.stringify(summary));
    console.error(`cockpit e2e: FAILED: ${summary.error}`);
    process.exit(1);
  }, opts.timeout * 1000);
  hardTimeout.unref();

  let code = 0;
  try {
    await run(opts, summary, cleanup);
    summary.ok = true;
  } catch (err) {
    summary.error = err instanceof CheckFailed ? err.message : String(err?.stack ?? err);
    code = 1;
  }
  for (const fn of cleanup) {
    try {
      await fn();
    } catch {
      // best effort
    }
  }
  summary.seconds = Math.round((Date.now() - started) / 100) / 10;
  console.log(JSON.stringify(summary));
  if (code !== 0) console.error(`cockpit e2e: FAILED: ${summary.error}`);
  clearTimeout(hardTimeout);
  process.exit(code);
}

main();
