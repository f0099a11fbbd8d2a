/**
 * The cockpit page: wires the DOM-free logic (protocol, state, drive, i18n,
 * connection) to the widgets, the three.js view and the uPlot plots.
 */

import './style.css';
import { TwinConnection, twinUrl } from './connection';
import {
  DriveScheduler,
  KeyboardDrive,
  ZERO,
  combine,
  gamepadToSetpoint,
  isZero,
  joypadToSetpoint,
  pixelsToJoypad,
  type DriveInputs,
  type Setpoint,
} from './drive';
import { LANGUAGES, defaultLanguage, isStringKey, translate, type Lang, type StringKey } from './i18n';
import { LivePlots, ProgramPlots } from './plots';
import { PROGRAMS } from './programs.generated';
import {
  GAIN_NAMES,
  controllerMessage,
  driveMessage,
  gainsMessage,
  pauseMessage,
  presetMessage,
  programMessage,
  pushMessage,
  recordMessage,
  resetMessage,
  scenarioMessage,
  startMessage,
  wsMessage,
  type ClientMessage,
  type Gains,
  type GainName,
  type ServerMessage,
} from './protocol';
import { RobotScene } from './scene';
import { CockpitStore, mpsToCmps, radToDeg, type CockpitSnapshot } from './state';

/** The push buttons' disturbance: 3 N for 0.1 s at the body top (the server's default height). */
// 1.5 N for 0.1 s at the body top: a firm finger push the stock controller recovers from
// (peak tilt about 0.25 rad in the twin); 3 N topples it.
const PUSH_FORCE_N = 1.5;
const PUSH_DURATION_S = 0.1;
/** Gain slider range (the protocol accepts 0..5). */
const GAIN_SLIDER_MAX = 3;
/** After the user moves a slider, ignore the server's echo of the gains for this long. */
const GAIN_ECHO_GRACE_MS = 1500;

declare global {
  interface Window {
    readonly __geeros: CockpitSnapshot;
  }
}

function el<T extends HTMLElement = HTMLElement>(testid: string): T {
  const found = document.querySelector<T>(`[data-testid="${testid}"]`);
  if (found === null) throw new Error(`cockpit: element data-testid="${testid}" is missing from index.html`);
  return found;
}

// ---------------------------------------------------------------- language

let lang: Lang = defaultLanguage(navigator.language);
const tr = (key: StringKey, params?: Record<string, string | number>): string => translate(lang, key, params);

function fmt(value: number, digits: number): string {
  return value.toLocaleString(lang === 'fr' ? 'fr-FR' : 'en-GB', {
    minimumFractionDigits: digits,
    maximumFractionDigits: digits,
  });
}

function applyStaticTranslations(): void {
  document.documentElement.lang = lang;
  document.title = `${tr('app.title')} – ${tr('app.cockpit')}`;
  document.querySelectorAll<HTMLElement>('[data-i18n]').forEach((node) => {
    const key = node.dataset['i18n'] ?? '';
    if (isStringKey(key)) node.textContent = tr(key);
  });
  document.querySelectorAll<HTMLElement>('[data-i18n-title]').forEach((node) => {
    const key = node.dataset['i18nTitle'] ?? '';
    if (isStringKey(key)) node.title = tr(key);
  });
  document.querySelectorAll<HTMLElement>('[data-i18n-aria]').forEach((node) => {
    const key = node.dataset['i18nAria'] ?? '';
    if (isStringKey(key)) node.setAttribute('aria-label', tr(key));
  });
  const pushTitle = tr('btn.pushTitle', { force: PUSH_FORCE_N, duration: PUSH_DURATION_S });
  el('push-forward').title = pushTitle;
  el('push-back').title = pushTitle;
}

// ---------------------------------------------------------------- store and connection

const store = new CockpitStore();
let snapshot: CockpitSnapshot = store.snapshot();
Object.defineProperty(window, '__geeros', { get: () => snapshot, enumerable: true });
function refreshSnapshot(): void {
  snapshot = store.snapshot();
}

let dirty = true;
let retryInMs = 0;
let helloDirty = false;

const connection = new TwinConnection(twinUrl(location), {
  onOpen() {
    store.setConnected(true);
    scheduler.reset();
    refreshSnapshot();
    dirty = true;
  },
  onClose(delay) {
    store.setConnected(false);
    retryInMs = delay;
    refreshSnapshot();
    dirty = true;
  },
  onMessage(message) {
    handleMessage(message);
  },
  onInvalid(error) {
    console.warn('geeros cockpit: invalid server message:', error);
    toast(tr('msg.invalid', { error }), true);
  },
});

function send(message: ClientMessage): void {
  connection.send(message);
}

function handleMessage(message: ServerMessage): void {
  switch (message.type) {
    case 'hello':
      store.onHello(message);
      helloDirty = true;
      break;
    case 'state':
      store.onState(message);
      refreshSnapshot();
      break;
    case 'event':
      store.onEvent(message);
      refreshSnapshot();
      toast(tr('msg.event', { t: fmt(message.t, 2), name: tr(`event.${message.name}`) }), message.name === 'fall');
      break;
    case 'ack': {
      const path = message.detail?.['path'];
      if (message.request === 'record' && typeof path === 'string') toast(tr('msg.recording', { path }));
      else if (message.request !== 'drive' && message.request !== 'gains') toast(tr('msg.ack', { request: message.request }));
      break;
    }
    case 'error':
      toast(tr('msg.error', { message: message.message }), true);
      break;
  }
  dirty = true;
}

// ---------------------------------------------------------------- messages to the user

let toastTimer: ReturnType<typeof setTimeout> | null = null;
function toast(text: string, error = false): void {
  const node = el('message');
  node.textContent = text;
  node.classList.toggle('error', error);
  node.classList.add('show');
  if (toastTimer !== null) clearTimeout(toastTimer);
  toastTimer = setTimeout(() => node.classList.remove('show'), error ? 6000 : 3000);
}

// ---------------------------------------------------------------- commands

el('start').addEventListener('click', () => {
  store.markStart();
  refreshSnapshot();
  send(startMessage());
});
el('push-forward').addEventListener('click', () => send(pushMessage('forward', PUSH_FORCE_N, PUSH_DURATION_S)));
el('push-back').addEventListener('click', () => send(pushMessage('back', PUSH_FORCE_N, PUSH_DURATION_S)));
el('reset').addEventListener('click', () => send(resetMessage()));
el('pause').addEventListener('click', () => send(pauseMessage(!(store.state?.paused ?? false))));
el('record').addEventListener('click', () => send(recordMessage(store.state?.recording === true ? 'stop' : 'start')));
el('lang').addEventListener('click', () => {
  lang = LANGUAGES[(LANGUAGES.indexOf(lang) + 1) % LANGUAGES.length] as Lang;
  applyStaticTranslations();
  plots?.setLanguage((key) => tr(key));
  buildGainHints();
  helloDirty = true;
  dirty = true;
});


const selects = {
  program: el<HTMLSelectElement>('program'),
  controller: el<HTMLSelectElement>('controller'),
  preset: el<HTMLSelectElement>('preset'),
  scenario: el<HTMLSelectElement>('scenario'),
};
selects.program.addEventListener('change', () => send(programMessage(selects.program.value)));
selects.controller.addEventListener('change', () => send(controllerMessage(selects.controller.value)));
selects.preset.addEventListener('change', () => send(presetMessage(selects.preset.value)));
selects.scenario.addEventListener('change', () => {
  if (selects.scenario.value !== '') send(scenarioMessage(selects.scenario.value));
});

function fillSelect(select: HTMLSelectElement, values: readonly string[], current: string | null, placeholder?: string): void {
  const wanted = placeholder === undefined ? [...values] : ['', ...values];
  const existing = [...select.options].map((o) => o.value);
  if (existing.join('\u0000') !== wanted.join('\u0000') || placeholder !== undefined) {
    const keep = select.value;
    select.replaceChildren(
      ...wanted.map((value) => {
        const option = document.createElement('option');
        option.value = value;
        option.textContent = value === '' && placeholder !== undefined ? placeholder : value;
        return option;
      }),
    );
    if (placeholder !== undefined) select.value = wanted.includes(keep) ? keep : '';
  }
  if (current !== null && document.activeElement !== select && wanted.includes(current)) select.value = current;
  select.disabled = values.length === 0;
}

// ---------------------------------------------------------------- gains

const gainInputs = {} as Record<GainName, { input: HTMLInputElement; output: HTMLOutputElement; hint: HTMLElement }>;
let lastGainEditAt = -Infinity;
{
  const box = el('gains');
  for (const name of GAIN_NAMES) {
    const row = document.createElement('label');
    row.className = 'gain';
    const label = document.createElement('span');
    label.className = 'name';
    label.textContent = name;
    const input = document.createElement('input');
    input.type = 'range';
    input.min = '0';
    input.max = String(GAIN_SLIDER_MAX);
    input.step = '0.05';
    input.value = '1';
    input.dataset['testid'] = `gain-${name}`;
    const output = document.createElement('output');
    output.textContent = '1.00';
    const hint = document.createElement('span');
    hint.className = 'hint';
    row.append(label, input, output, hint);
    box.appendChild(row);
    gainInputs[name] = { input, output, hint };
    input.addEventListener('input', () => {
      lastGainEditAt = performance.now();
      output.textContent = Number(input.value).toFixed(2);
      send(gainsMessage({ [name]: Number(input.value) }));
    });
  }
}
function buildGainHints(): void {
  for (const name of GAIN_NAMES) gainInputs[name].hint.textContent = tr(`gain.${name}`);
}
el('gains-reset').addEventListener('click', () => {
  lastGainEditAt = performance.now();
  const all = Object.fromEntries(GAIN_NAMES.map((name) => [name, 1])) as Gains;
  for (const name of GAIN_NAMES) {
    gainInputs[name].input.value = '1';
    gainInputs[name].output.textContent = '1.00';
  }
  send(gainsMessage(all));
});

// ---------------------------------------------------------------- the program's controls

type ProgramName = keyof typeof PROGRAMS;

function programInfo(name: string | null | undefined): (typeof PROGRAMS)[ProgramName] | null {
  return name !== null && name !== undefined && Object.prototype.hasOwnProperty.call(PROGRAMS, name)
    ? PROGRAMS[name as ProgramName]
    : null;
}

/** The running program's controls (its dashboard's), their values, the last send. */
let shownProgram: string | null = null;
let shownLang: Lang | null = null;
let controlValues: Record<string, number> = {};
let lastControlsSentAt = -Infinity;

function sendControls(): void {
  if (!connection.open || Object.keys(controlValues).length === 0) return;
  lastControlsSentAt = performance.now();
  send(wsMessage(controlValues));
}

function buildProgramPanel(name: string): void {
  const info = programInfo(name);
  const panel = el('program-panel');
  const box = el('program-controls');
  box.replaceChildren();
  controlValues = {};
  const lab = info !== null && info.controls.length > 0;
  panel.hidden = !lab;
  el('gains-panel').hidden = lab;
  el('drive').hidden = lab && info?.setup !== 'balancing';
  el('plots').hidden = info !== null && info.plots.length > 0;
  el('program-plots').hidden = !el('plots').hidden;
  if (info !== null) {
    el('program-summary').textContent = tr('program.maker', {
      file: info.maker,
      summary: lang === 'fr' ? info.summary_fr : info.summary_en,
    });
    for (const c of info.controls) {
      controlValues[c.key] = c.initial;
      const row = document.createElement('label');
      row.className = 'gain';
      const label = document.createElement('span');
      label.className = 'name';
      label.textContent = lang === 'fr' ? c.label_fr : c.label_en;
      const output = document.createElement('output');
      let input: HTMLInputElement | HTMLSelectElement;
      if (c.options.length > 0) {
        const select = document.createElement('select');
        for (const [value, en, fr] of c.options) {
          const option = document.createElement('option');
          option.value = String(value);
          option.textContent = lang === 'fr' ? fr : en;
          select.appendChild(option);
        }
        input = select;
      } else {
        const range = document.createElement('input');
        range.type = 'range';
        range.min = String(c.low);
        range.max = String(c.high);
        range.step = String(c.step);
        input = range;
      }
      input.value = String(c.initial);
      input.dataset['testid'] = `ctl-${c.key}`;
      output.textContent = c.options.length > 0 ? '' : String(c.initial);
      input.addEventListener('input', () => {
        controlValues[c.key] = Number(input.value);
        if (c.options.length === 0) output.textContent = input.value;
        sendControls();
      });
      row.append(label, input, output);
      box.appendChild(row);
    }
  }
  programPlots?.rebuild(
    (info?.plots ?? []).map((p) => ({ title: lang === 'fr' ? p.title_fr : p.title_en, keys: p.keys })),
    tr('plot.time'),
  );
  shownProgram = name;
  shownLang = lang;
}

// The dashboards resend their controls periodically (MyViz: every 100 ms, the heading
// dashboard every 500 ms), which keeps the program's 2 s timeout from firing.
setInterval(() => {
  const info = programInfo(shownProgram);
  if (info === null || info.controls.length === 0) return;
  if (performance.now() - lastControlsSentAt >= info.dashboard_period_s * 1000 - 5) sendControls();
}, 50);

// ---------------------------------------------------------------- driving

const keyboard = new KeyboardDrive();
const scheduler = new DriveScheduler();
const inputs: DriveInputs = { joypad: null, keyboard: null, gamepad: null };
let currentSetpoint: Setpoint = ZERO;

function isTextOrSliderTarget(target: EventTarget | null): boolean {
  return target instanceof HTMLInputElement || target instanceof HTMLSelectElement || target instanceof HTMLTextAreaElement;
}

window.addEventListener('keydown', (ev) => {
  if (ev.altKey || ev.ctrlKey || ev.metaKey || isTextOrSliderTarget(ev.target)) return;
  if (keyboard.press(ev.key)) {
    ev.preventDefault();
    inputs.keyboard = keyboard.setpoint();
    driveTick();
  }
});
window.addEventListener('keyup', (ev) => {
  if (keyboard.release(ev.key)) {
    ev.preventDefault();
    inputs.keyboard = keyboard.active ? keyboard.setpoint() : null;
    driveTick();
  }
});
window.addEventListener('blur', () => {
  keyboard.releaseAll();
  inputs.keyboard = null;
  inputs.joypad = null;
  driveTick();
});

{
  const pad = el('joypad');
  const knob = pad.querySelector<HTMLElement>('.knob');
  let pointerId: number | null = null;
  const move = (ev: PointerEvent): void => {
    const rect = pad.getBoundingClientRect();
    const radius = rect.width / 2;
    const { nx, ny } = pixelsToJoypad(ev.clientX - rect.left - radius, ev.clientY - rect.top - radius, radius);
    if (knob !== null) knob.style.transform = `translate(${nx * radius}px, ${-ny * radius}px)`;
    inputs.joypad = joypadToSetpoint(nx, ny);
    driveTick();
  };
  const release = (ev: PointerEvent): void => {
    if (ev.pointerId !== pointerId) return;
    pointerId = null;
    pad.classList.remove('active');
    if (knob !== null) knob.style.transform = '';
    inputs.joypad = null;
    driveTick();
  };
  pad.addEventListener('pointerdown', (ev) => {
    ev.preventDefault();
    pointerId = ev.pointerId;
    pad.setPointerCapture(ev.pointerId);
    pad.classList.add('active');
    move(ev);
  });
  pad.addEventListener('pointermove', (ev) => {
    if (ev.pointerId === pointerId) move(ev);
  });
  pad.addEventListener('pointerup', release);
  pad.addEventListener('pointercancel', release);
  pad.addEventListener('lostpointercapture', release);
}

let gamepadName: string | null = null;
function pollGamepad(): void {
  const pads = typeof navigator.getGamepads === 'function' ? navigator.getGamepads() : [];
  const pad = [...pads].find((p): p is Gamepad => p !== null && p.connected);
  const name = pad === undefined ? null : pad.id;
  if (name !== gamepadName) {
    gamepadName = name;
    dirty = true;
  }
  const sp = pad === undefined ? null : gamepadToSetpoint(pad.axes);
  inputs.gamepad = sp !== null && !isZero(sp) ? sp : null;
}

function driveTick(): void {
  pollGamepad();
  const { setpoint } = combine(inputs);
  if (setpoint.vref !== currentSetpoint.vref || setpoint.xiref !== currentSetpoint.xiref) dirty = true;
  currentSetpoint = setpoint;
  if (!connection.open) return;
  const due = scheduler.poll(setpoint, performance.now());
  if (due !== null) send(driveMessage(due.vref, due.xiref));
}
setInterval(driveTick, 25);

// ---------------------------------------------------------------- view

let scene: RobotScene | null = null;
try {
  scene = new RobotScene(el('scene'), store.path.x.capacity);
} catch (err) {
  console.warn('geeros cockpit: no 3D view:', err);
  const notice = document.createElement('div');
  notice.className = 'notice';
  notice.dataset['i18n'] = 'view.noWebgl';
  el('scene').appendChild(notice);
}

let plots: LivePlots | null = null;
let programPlots: ProgramPlots | null = null;
try {
  plots = new LivePlots(el('plots'), store.plots, (key) => tr(key));
  programPlots = new ProgramPlots(el('program-plots'), store.values);
} catch (err) {
  console.warn('geeros cockpit: no plots:', err);
}

function badge(text: string, kind: string): HTMLElement {
  const node = document.createElement('span');
  node.className = `badge ${kind}`;
  node.dataset['testid'] = `badge-${kind}`;
  node.textContent = text;
  return node;
}

function updateDom(): void {
  const conn = el('connection');
  const connText = conn.querySelector<HTMLElement>('.conn-text');
  const state = store.connected ? 'open' : retryInMs > 0 ? 'closed' : 'connecting';
  conn.dataset['state'] = state;
  if (connText !== null) {
    connText.textContent =
      state === 'open'
        ? tr('conn.connected')
        : state === 'closed'
          ? tr('conn.disconnected', { seconds: fmt(retryInMs / 1000, 1) })
          : tr('conn.connecting');
  }

  if (helloDirty && store.hello !== null) {
    helloDirty = false;
    const hello = store.hello;
    el('server-version').textContent = tr('app.server', { version: hello.version });
    fillSelect(selects.program, hello.programs, hello.program);
    if (hello.program !== shownProgram || lang !== shownLang) buildProgramPanel(hello.program);
    fillSelect(selects.controller, hello.controllers, store.state?.controller ?? hello.controller);
    fillSelect(selects.preset, hello.presets, store.state?.preset ?? hello.preset);
    fillSelect(selects.scenario, hello.scenarios, null, tr('select.scenarioNone'));
  }

  const s = store.state;
  const badges = el('status');
  if (s === null) {
    badges.replaceChildren(badge(tr('status.noState'), 'waiting'));
  } else {
    const balancing = programInfo(s.program)?.setup === 'balancing';
    const runningText = balancing ? tr('status.running') : tr('status.control');
    const idleText = balancing || s.program === 'geeros' ? tr('status.idle') : tr('status.startup');
    const list = [
      s.fallen ? badge(tr('status.fallen'), 'fallen') : s.running ? badge(runningText, 'running') : badge(idleText, 'idle'),
    ];
    if (s.paused) list.push(badge(tr('status.paused'), 'paused'));
    if (s.recording) list.push(badge(tr('status.recording'), 'recording'));
    if (s.replaying) list.push(badge(tr('status.replaying'), 'replaying'));
    badges.replaceChildren(...list);

    el('speed').textContent = fmt(mpsToCmps(s.v_m), 1);
    el('tilt').textContent = fmt(radToDeg(s.theta), 2);
    el('yaw-rate').textContent = fmt(store.yawSign * radToDeg(s.xi), 1);
    el('time').textContent = fmt(s.t, 2);
    el('ticks').textContent = String(s.ticks);
    el('missed').textContent = String(s.missed);
    el('position').textContent = `${fmt(s.x_m, 2)} ; ${fmt(s.y_m, 2)}`;
    if (store.hello !== null) {
      if (document.activeElement !== selects.controller) selects.controller.value = s.controller;
      if (document.activeElement !== selects.preset) selects.preset.value = s.preset;
    }

    const pause = el('pause');
    pause.textContent = s.paused ? tr('btn.resume') : tr('btn.pause');
    pause.setAttribute('aria-pressed', String(s.paused));
    const record = el('record');
    record.textContent = s.recording ? tr('btn.stopRecord') : tr('btn.record');
    record.setAttribute('aria-pressed', String(s.recording));

    if (performance.now() - lastGainEditAt > GAIN_ECHO_GRACE_MS) {
      for (const name of GAIN_NAMES) {
        const { input, output } = gainInputs[name];
        if (document.activeElement === input) continue;
        input.value = String(s.gains[name]);
        output.textContent = s.gains[name].toFixed(2);
      }
    }
  }

  // The yaw-rate set-point in the sign of /ws and MyViz (the hello's), as the plots.
  el('setpoint').textContent = `${fmt(currentSetpoint.vref, 0)} cm/s, ${fmt(store.yawSign * currentSetpoint.xiref, 0)} deg/s`;
  const gp = el('gamepad');
  gp.textContent = gamepadName === null ? tr('drive.noGamepad') : tr('drive.gamepad', { name: gamepadName.slice(0, 32) });
}

let lastPlotAt = 0;
function frame(now: number): void {
  if (dirty) {
    dirty = false;
    updateDom();
  }
  if (plots !== null && now - lastPlotAt > 40) {
    lastPlotAt = now;
    if (el('plots').hidden) programPlots?.update();
    else plots.update();
  }
  scene?.render(store.state, store.path, store.hello?.geometry);
  requestAnimationFrame(frame);
}

applyStaticTranslations();
buildGainHints();
connection.connect();
requestAnimationFrame(frame);
