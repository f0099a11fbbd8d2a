/**
 * Live plots (uPlot) of the last ~10 s: tilt, speed, yaw rate, motor voltages.
 * Data come from the store's PlotHistory, already in display units.
 */

import uPlot from 'uplot';
import 'uplot/dist/uPlot.min.css';
import type { StringKey } from './i18n';
import type { PlotHistory, SeriesName, ValueHistory } from './state';

/** Height of each plot area, px (four of them fill the side panel at 900 px). */
const PLOT_HEIGHT = 145;

export interface PlotSpec {
  id: string;
  title: StringKey;
  series: { name: SeriesName; label: StringKey; color: string; dash?: number[] }[];
  /** Smallest y range shown, so that noise near zero is not blown up. */
  minSpan: number;
}

export const PLOTS: readonly PlotSpec[] = [
  {
    id: 'tilt',
    title: 'plot.tilt',
    minSpan: 2,
    series: [
      { name: 'theta', label: 'series.theta', color: '#2f6db5' },
      { name: 'theta_est', label: 'series.theta_est', color: '#e0662b', dash: [6, 4] },
    ],
  },
  {
    id: 'speed',
    title: 'plot.speed',
    minSpan: 10,
    series: [
      { name: 'v_m', label: 'series.v_m', color: '#2f6db5' },
      { name: 'vref', label: 'series.vref', color: '#7a869a', dash: [6, 4] },
    ],
  },
  {
    id: 'yaw',
    title: 'plot.yaw',
    minSpan: 20,
    series: [
      { name: 'xi', label: 'series.xi', color: '#2f6db5' },
      { name: 'xiref', label: 'series.xiref', color: '#7a869a', dash: [6, 4] },
    ],
  },
  {
    id: 'voltage',
    title: 'plot.voltage',
    minSpan: 1,
    series: [
      { name: 'V_RD', label: 'series.V_RD', color: '#c2410c' },
      { name: 'V_RG', label: 'series.V_RG', color: '#15803d' },
    ],
  },
];

/** y range including [lo, hi] and at least `minSpan` wide, centred on the data. */
export function paddedRange(lo: number | null, hi: number | null, minSpan: number): [number, number] {
  if (lo === null || hi === null || !Number.isFinite(lo) || !Number.isFinite(hi)) return [-minSpan / 2, minSpan / 2];
  const span = Math.max(minSpan, (hi - lo) * 1.15);
  const mid = (lo + hi) / 2;
  return [mid - span / 2, mid + span / 2];
}

export class LivePlots {
  private readonly plots: { spec: PlotSpec; plot: uPlot; titleEl: HTMLElement; box: HTMLElement }[] = [];
  private readonly resizeObserver: ResizeObserver;

  constructor(
    container: HTMLElement,
    private readonly history: PlotHistory,
    tr: (key: StringKey) => string,
  ) {
    for (const spec of PLOTS) {
      const box = document.createElement('div');
      box.className = 'plot';
      box.dataset['testid'] = `plot-${spec.id}`;
      const titleEl = document.createElement('div');
      titleEl.className = 'plot-title';
      box.appendChild(titleEl);
      container.appendChild(box);
      const plot = new uPlot(this.options(spec, tr, box.clientWidth), this.data(spec), box);
      this.plots.push({ spec, plot, titleEl, box });
    }
    this.setLanguage(tr);
    this.resizeObserver = new ResizeObserver(() => this.resize());
    this.resizeObserver.observe(container);
  }

  private options(spec: PlotSpec, tr: (key: StringKey) => string, width: number): uPlot.Options {
    return {
      width: Math.max(200, width),
      height: PLOT_HEIGHT,
      pxAlign: false,
      cursor: { drag: { x: false, y: false } },
      legend: { show: true, live: false },
      scales: {
        x: { time: false },
        y: { range: (_u, lo, hi) => paddedRange(lo, hi, spec.minSpan) },
      },
      axes: [
        { size: 28, font: '11px system-ui, sans-serif', grid: { stroke: '#e4e8ee' }, ticks: { stroke: '#cfd6df' } },
        { size: 44, font: '11px system-ui, sans-serif', grid: { stroke: '#e4e8ee' }, ticks: { stroke: '#cfd6df' } },
      ],
      series: [
        { label: tr('plot.time') },
        ...spec.series.map((s) => ({
          label: tr(s.label),
          stroke: s.color,
          width: 1.6,
          ...(s.dash === undefined ? {} : { dash: s.dash }),
          points: { show: false },
        })),
      ],
    };
  }

  private data(spec: PlotSpec): uPlot.AlignedData {
    return this.history.columns(spec.series.map((s) => s.name)) as uPlot.AlignedData;
  }

  /** Redraw all plots from the history (call at a few tens of Hz). */
  update(): void {
    for (const { spec, plot } of this.plots) {
      const data = this.data(spec);
      const t = data[0] as number[];
      const tEnd = t.length > 0 ? (t[t.length - 1] as number) : 0;
      const tStart = Math.min(t.length > 0 ? (t[0] as number) : 0, tEnd - this.history.window_s);
      plot.batch(() => {
        plot.setData(data, false);
        plot.setScale('x', { min: Math.max(tStart, tEnd - this.history.window_s), max: Math.max(tEnd, tStart + 1) });
      });
    }
  }

  setLanguage(tr: (key: StringKey) => string): void {
    for (const { spec, plot, titleEl, box } of this.plots) {
      titleEl.textContent = tr(spec.title);
      // uPlot has no API to relabel a series: update the legend cells directly.
      // The x series has a legend row only when the legend is live.
      const labels = [...box.querySelectorAll<HTMLElement>('.u-legend .u-series .u-label')];
      const names = spec.series.map((s) => tr(s.label));
      if (labels.length > names.length) names.unshift(tr('plot.time'));
      labels.forEach((el, i) => {
        const name = names[i];
        if (name !== undefined) el.textContent = name;
      });
      const series0 = plot.series[0];
      if (series0 !== undefined) series0.label = tr('plot.time');
    }
  }

  private resize(): void {
    for (const { plot, box } of this.plots) {
      const width = Math.max(200, box.clientWidth);
      if (Math.abs(width - plot.width) > 1) plot.setSize({ width, height: PLOT_HEIGHT });
    }
  }
}

/** One plot of a program's dashboard: its title and the /ws keys drawn. */
export interface ProgramPlotSpec {
  readonly title: string;
  readonly keys: readonly string[];
}

const PROGRAM_COLORS = ['#7a869a', '#2f6db5', '#c2410c', '#15803d', '#8e44ad'];

/**
 * The running program's dashboard plots (programs.generated.ts), drawn from the /ws
 * keys of `state.values`; rebuilt when the program or the language changes.
 */
export class ProgramPlots {
  private plots: { spec: ProgramPlotSpec; plot: uPlot; box: HTMLElement }[] = [];
  private readonly resizeObserver: ResizeObserver;

  constructor(
    private readonly container: HTMLElement,
    private readonly history: ValueHistory,
  ) {
    this.resizeObserver = new ResizeObserver(() => {
      for (const { plot, box } of this.plots) {
        const width = Math.max(200, box.clientWidth);
        if (Math.abs(width - plot.width) > 1) plot.setSize({ width, height: PLOT_HEIGHT });
      }
    });
    this.resizeObserver.observe(container);
  }

  /** Replace the plots by `specs` (an empty list removes them). */
  rebuild(specs: readonly ProgramPlotSpec[], timeLabel: string): void {
    for (const { plot } of this.plots) plot.destroy();
    this.plots = [];
    this.container.replaceChildren();
    specs.forEach((spec, i) => {
      const box = document.createElement('div');
      box.className = 'plot';
      box.dataset['testid'] = `program-plot-${i}`;
      const titleEl = document.createElement('div');
      titleEl.className = 'plot-title';
      titleEl.textContent = spec.title;
      box.appendChild(titleEl);
      this.container.appendChild(box);
      const options: uPlot.Options = {
        width: Math.max(200, box.clientWidth),
        height: PLOT_HEIGHT,
        pxAlign: false,
        cursor: { drag: { x: false, y: false } },
        legend: { show: true, live: false },
        scales: { x: { time: false }, y: { range: (_u, lo, hi) => paddedRange(lo, hi, 1) } },
        axes: [
          { size: 28, font: '11px system-ui, sans-serif', grid: { stroke: '#e4e8ee' } },
          { size: 44, font: '11px system-ui, sans-serif', grid: { stroke: '#e4e8ee' } },
        ],
        series: [
          { label: timeLabel },
          ...spec.keys.map((key, j) => ({
            label: key,
            stroke: PROGRAM_COLORS[j % PROGRAM_COLORS.length] as string,
            width: 1.6,
            points: { show: false },
          })),
        ],
      };
      const plot = new uPlot(options, this.history.columns(spec.keys) as uPlot.AlignedData, box);
      this.plots.push({ spec, plot, box });
    });
  }

  update(): void {
    for (const { spec, plot } of this.plots) {
      const data = this.history.columns(spec.keys);
      const t = data[0] as number[];
      const tEnd = t.length > 0 ? (t[t.length - 1] as number) : 0;
      plot.batch(() => {
        plot.setData(data as uPlot.AlignedData, false);
        plot.setScale('x', { min: tEnd - this.history.window_s, max: Math.max(tEnd, 1) });
      });
    }
  }
}
