// The Navigate view: run an episode (POST /v1/navigate) on the Plan view's map,
// start and goal, then replay it move by move: the true map, the agent's belief,
// the sensor footprint, the replans, and the planning time of each move.

import uPlot from "../vendor/uplot/uPlot.esm.js";
import * as api from "./api.js";
import { MapView, drawMarker, drawPath } from "./view.js";

const $ = (id) => document.getElementById(id);

const FREE = [255, 255, 255];
const KNOWN = [31, 41, 51];  // blocked, and the agent knows it
const UNSEEN = [197, 204, 211];  // blocked, not yet seen
const WRONG = [250, 200, 200];  // believed blocked, free in truth

export class NavigateView {
  constructor(status, plan) {
    this.status = status;
    this.plan = plan;
    this.episode = null;
    this.index = 0;
    this.timer = 0;
    this.view = new MapView($("nav-canvas"));
    this.view.layers.push((ctx, view) => this._drawLayers(ctx, view));
    this.chart = null;
    $("nav-run").addEventListener("click", () => this.status.run("Running the episode", () => this.run()));
    // Disabled in the page until this module has loaded: a click before it did nothing.
    $("nav-run").disabled = false;
    $("nav-play").addEventListener("click", () => (this.timer ? this.pause() : this.play()));
    $("nav-step").addEventListener("click", () => { this.pause(); this.seek(this.index + 1); });
    $("nav-back").addEventListener("click", () => { this.pause(); this.seek(this.index - 1); });
    $("nav-slider").addEventListener("input", (e) => { this.pause(); this.seek(Number(e.target.value)); });
    $("nav-speed").addEventListener("change", () => { if (this.timer) { this.pause(); this.play(); } });
    $("nav-canvas").addEventListener("keydown", (e) => {
      if (!this.episode) return;
      if (e.key === " ") { e.preventDefault(); this.timer ? this.pause() : this.play(); }
      if (e.key === ".") this.seek(this.index + 1);
      if (e.key === ",") this.seek(this.index - 1);
    });
  }

  shown() {
    if (!this.episode && this.plan.grid) this.view.setGrid(this.plan.grid.clone());
  }

  async run() {
    const kind = $("nav-kind").value;
    const episode = {
      kind,
      sensor_radius: Number($("nav-radius").value),
      sensor: $("nav-sensor").value,
      seed: Number($("nav-seed").value),
    };
    if (kind === "changes") {
      episode.changes = { cells: Number($("nav-cells").value), every: Number($("nav-every").value) };
    }
    const body = this.plan.request({ planner: $("nav-planner").value, episode });
    delete body.measure_memory;
    const reply = await api.post("/v1/navigate", body);
    this.pause();
    this.episode = { reply, kind, radius: episode.sensor_radius, sensor: episode.sensor,
      grid: this.plan.grid.clone(), start: this.plan.start, goal: this.plan.goal };
    this._metrics(reply);
    this._chart(reply);
    const last = reply.moves.length - 1;
    for (const id of ["nav-play", "nav-step", "nav-back", "nav-slider"]) $(id).disabled = false;
    $("nav-slider").max = String(Math.max(last, 0));
    this.view.setGrid(this.episode.grid.clone());
    this.seek(0);
    return `Episode ${reply.status} after ${reply.metrics.moves} moves, ${reply.metrics.replans} replans`;
  }

  play() {
    if (!this.episode) return;
    if (this.index >= this.episode.reply.moves.length - 1) this.seek(0);
    const every = 1000 / Number($("nav-speed").value);
    this.timer = setInterval(() => {
      if (this.index >= this.episode.reply.moves.length - 1) this.pause();
      else this.seek(this.index + 1);
    }, every);
    $("nav-play").textContent = "Pause";
  }

  pause() {
    clearInterval(this.timer);
    this.timer = 0;
    $("nav-play").textContent = "Play";
  }

  // Show the world and the belief as they were at move i (replayed from the start).
  seek(i) {
    const { reply, grid, kind } = this.episode;
    const moves = reply.moves;
    i = Math.max(0, Math.min(i, moves.length - 1));
    this.index = i;
    const truth = grid.cells.slice();
    // With unknown terrain the agent starts believing every cell free; otherwise it
    // starts with the true map and learns the changes it senses.
    const belief = kind === "unknown" ? new Uint8Array(truth.length) : truth.slice();
    const w = grid.width;
    for (let k = 0; k <= i && k < moves.length; k++) {
      for (const [x, y, b] of moves[k].world_changes || []) truth[y * w + x] = b ? 1 : 0;
      for (const [x, y, b] of moves[k].observed || []) belief[y * w + x] = b ? 1 : 0;
    }
    this.view.grid.cells = truth;
    this.view.paintCells((c) =>
      truth[c] ? (belief[c] ? KNOWN : UNSEEN) : belief[c] ? WRONG : FREE);
    const ended = i === moves.length - 1;
    $("nav-slider").value = String(i);
    $("nav-move").textContent = `move ${i} of ${moves.length - 1}${ended ? ` (${reply.status})` : ""}`;
    $("nav-canvas").dataset.replay = ended ? "ended" : "playing";
    $("nav-canvas").dataset.move = String(i);
    if (this.chart) this.chart.redraw(false, false);
  }

  _drawLayers(ctx, view) {
    if (!this.episode) return;
    const { reply, radius, sensor, goal } = this.episode;
    const moves = reply.moves;
    const here = moves.length ? moves[this.index].cell : this.episode.start;
    ctx.save();
    ctx.fillStyle = "rgba(64,156,255,.25)";
    if (sensor === "chebyshev") {
      ctx.fillRect(here[0] - radius, here[1] - radius, 2 * radius + 1, 2 * radius + 1);
    } else {
      ctx.beginPath();
      ctx.arc(here[0] + 0.5, here[1] + 0.5, radius + 0.5, 0, 2 * Math.PI);
      ctx.fill();
    }
    ctx.restore();
    drawPath(ctx, view, reply.trajectory.slice(0, this.index + 1), "#1c64f2", 2.5);
    ctx.save();
    ctx.fillStyle = "#e8590c";
    for (let k = 0; k <= this.index && k < moves.length; k++) {
      if (!moves[k].replanned) continue;
      const [x, y] = moves[k].cell;
      const r = Math.max(0.25, 3 / view.scale);
      ctx.beginPath();
      ctx.arc(x + 0.5, y + 0.5, r, 0, 2 * Math.PI);
      ctx.fill();
    }
    ctx.restore();
    drawMarker(ctx, view, goal, "#c92a2a", "G");
    drawMarker(ctx, view, here, "#2f9e44", "A");
  }

  _metrics(reply) {
    const dl = $("nav-metrics");
    dl.replaceChildren();
    const rows = [["status", reply.status], ["planner", reply.planner],
      ...Object.entries(reply.metrics)];
    for (const [k, v] of rows) {
      const dt = document.createElement("dt"); dt.textContent = k;
      const dd = document.createElement("dd");
      dd.textContent = typeof v === "number" && !Number.isInteger(v) ? v.toFixed(3) : String(v ?? "-");
      dl.append(dt, dd);
    }
  }

  _chart(reply) {
    const box = $("nav-chart");
    if (this.chart) this.chart.destroy();
    box.replaceChildren();
    const xs = reply.moves.map((m) => m.move);
    const ys = reply.moves.map((m) => m.planning_ms);
    const replans = reply.moves.map((m) => (m.replanned ? m.planning_ms : null));
    const width = Math.max(280, box.clientWidth - 10);
    this.chart = new uPlot({
      width, height: 200, title: "Planning time per move (ms)",
      scales: { x: { time: false } },
      series: [
        { label: "move" },
        { label: "planning_ms", stroke: "#1c64f2", width: 1.5, points: { show: false } },
        { label: "replanned", stroke: "#e8590c", paths: () => null,
          points: { show: true, size: 6, fill: "#e8590c" } },
      ],
      hooks: { draw: [(u) => this._cursor(u)] },
    }, [xs, ys, replans], box);
  }

  _cursor(u) {
    if (!this.episode) return;
    const x = Math.round(u.valToPos(this.index, "x", true));
    const { ctx } = u;
    ctx.save();
    ctx.strokeStyle = "#2f9e44";
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(x, u.bbox.top);
    ctx.lineTo(x, u.bbox.top + u.bbox.height);
    ctx.stroke();
    ctx.restore();
  }
}
