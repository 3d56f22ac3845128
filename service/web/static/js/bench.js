// The Benchmarks view: the sweeps (GET /v1/benchmarks/sweeps), and for one sweep and
// metric the paper-style chart (mean over a setting's solved runs, one line per
// planner against the varied parameter), the Table-1 view and the claim checks.

import uPlot from "../vendor/uplot/uPlot.esm.js";
import * as api from "./api.js";
import { COLOURS } from "./view.js";

const $ = (id) => document.getElementById(id);
const LABELS = { solving_time_ms: "solving time (ms)", memory_kb: "memory (KB)",
  path_cost: "path cost", expansions: "expansions" };
const TABLE = ["path_cost", "memory_kb", "solving_time_ms"];

export class BenchView {
  constructor(status) {
    this.status = status;
    this.chart = null;
    $("bench-sweep").addEventListener("change", () => this._reload());
    $("bench-metric").addEventListener("change", () => this._reload());
  }

  _reload() {
    const id = $("bench-sweep").value;
    if (id) this.status.run(`Loading sweep ${id}`, () => this.show(Number(id), $("bench-metric").value));
  }

  async init() {
    const sweeps = await api.get("/v1/benchmarks/sweeps?limit=1000");
    const body = $("bench-sweeps").tBodies[0];
    body.replaceChildren();
    const select = $("bench-sweep");
    select.length = 0;
    for (const s of sweeps) {
      const tr = body.insertRow();
      tr.dataset.sweep = String(s.id);
      for (const v of [s.id, s.preset, s.status, `${s.done} / ${s.planned}`, s.planners.join(", "),
        (s.started_at || "").slice(0, 19).replace("T", " ")]) tr.insertCell().textContent = v;
      select.append(new Option(`${s.id}: ${s.preset}`, String(s.id)));
    }
    if (!sweeps.length) return "No sweeps yet: run `gridpilot bench run --preset smoke`";
    const chosen = new URLSearchParams(location.search).get("sweep");
    select.value = chosen && sweeps.some((s) => String(s.id) === chosen) ? chosen : String(sweeps.at(-1).id);
    await this.show(Number(select.value), $("bench-metric").value);
    return `${sweeps.length} sweep${sweeps.length > 1 ? "s" : ""}`;
  }

  async _groups(id, metric) {
    const q = new URLSearchParams({ sweep: id, group_by: "planner,setting", metric, limit: "10000" });
    q.append("where", "status=found");  // as the report: failures have no cost to average
    return (await api.get(`/v1/benchmarks/results?${q}`)).items;
  }

  async show(id, metric) {
    const sweep = await api.get(`/v1/benchmarks/sweeps/${id}`);
    const settings = (sweep.config && sweep.config.settings) || {};
    const varied = (sweep.config && sweep.config.varied) || "setting";
    const xOf = (label) => (label in settings ? Number(settings[label]) : label);
    const groups = await this._groups(id, metric);
    this._chart(sweep, varied, xOf, groups, metric);
    const tables = await Promise.all(TABLE.map((m) => this._groups(id, m)));
    this._table(sweep, xOf, tables);
    const claims = await api.get(`/v1/benchmarks/claims?sweep=${id}`);
    this._claims(claims);
    return `Sweep ${id} (${sweep.preset})`;
  }

  _chart(sweep, varied, xOf, groups, metric) {
    const box = $("bench-chart");
    if (this.chart) this.chart.destroy();
    box.replaceChildren();
    const planners = [...new Set(groups.map((g) => g.planner))];
    let xs = [...new Set(groups.map((g) => xOf(g.setting)))];
    const numeric = xs.every((x) => typeof x === "number" && Number.isFinite(x));
    xs = numeric ? xs.sort((a, b) => a - b) : xs.sort();
    const index = new Map(xs.map((x, i) => [x, i]));
    const data = [numeric ? xs : xs.map((_, i) => i)];
    for (const p of planners) {
      const ys = xs.map(() => null);
      for (const g of groups) if (g.planner === p) ys[index.get(xOf(g.setting))] = g.mean;
      data.push(ys);
    }
    box.dataset.sweep = String(sweep.id);
    box.dataset.planners = planners.join(",");
    box.dataset.points = String(groups.length);
    const width = Math.max(300, Math.min(box.clientWidth - 10, 1100));
    this.chart = new uPlot({
      width, height: 360,
      title: `${sweep.preset}: ${LABELS[metric] || metric} against ${varied} (mean of solved runs)`,
      scales: { x: { time: false } },
      axes: [{ label: varied,
        // Whole-numbered settings (walls, sizes) get whole-numbered ticks.
        incrs: !numeric || xs.every(Number.isInteger) ? [1, 2, 5, 10, 20, 25, 50, 100, 200, 500] : undefined,
        values: numeric ? undefined : (u, ticks) => ticks.map((t) => xs[t] ?? "") },
        { label: LABELS[metric] || metric, size: 70 }],
      series: [{ label: varied },
        ...planners.map((p, i) => ({ label: p, stroke: COLOURS[i % 10], width: 2,
          points: { show: true, size: 5, fill: COLOURS[i % 10] } }))],
    }, data, box);
  }

  // Table 1's layout: one row per setting and planner, the best of each metric bold.
  _table(sweep, xOf, tables) {
    const by = new Map();  // setting -> planner -> [metric means]
    tables.forEach((groups, m) => {
      for (const g of groups) {
        if (!by.has(g.setting)) by.set(g.setting, new Map());
        const row = by.get(g.setting);
        if (!row.has(g.planner)) row.set(g.planner, TABLE.map(() => null));
        row.get(g.planner)[m] = g.mean;
      }
    });
    const table = document.createElement("table");
    table.className = "results";
    table.createTHead().insertRow().append(...["setting", "planner", ...TABLE.map((m) => LABELS[m])]
      .map((t) => Object.assign(document.createElement("th"), { textContent: t })));
    const body = table.createTBody();
    const settings = [...by.keys()].sort((a, b) => (xOf(a) > xOf(b) ? 1 : xOf(a) < xOf(b) ? -1 : 0));
    for (const s of settings) {
      const rows = by.get(s);
      const best = TABLE.map((_, m) => Math.min(...[...rows.values()].map((v) => v[m] ?? Infinity)));
      for (const [planner, values] of rows) {
        const tr = body.insertRow();
        tr.insertCell().textContent = s;
        tr.insertCell().textContent = planner;
        values.forEach((v, m) => {
          const td = tr.insertCell();
          const text = v === null ? "-" : v.toFixed(3);
          if (v !== null && v <= best[m] * (1 + 1e-9)) td.append(Object.assign(document.createElement("b"), { textContent: text }));
          else td.textContent = text;
        });
      }
    }
    $("bench-table").replaceChildren(table);
  }

  _claims(claims) {
    const body = $("bench-claims").tBodies[0];
    body.replaceChildren();
    const word = { true: "holds", false: "does not hold", null: "not checked" };
    for (const c of claims) {
      const tr = body.insertRow();
      tr.insertCell().textContent = c.section;
      tr.insertCell().textContent = c.claim;
      const verdict = tr.insertCell();
      verdict.append(Object.assign(document.createElement("b"), { textContent: word[String(c.holds)] }));
      tr.insertCell().textContent = c.detail;
    }
    if (!claims.length) {
      const td = body.insertRow().insertCell();
      td.colSpan = 4;
      td.textContent = "The paper makes no claim about this sweep's preset.";
    }
  }
}
