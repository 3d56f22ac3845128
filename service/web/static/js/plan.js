// The Plan view: choose, upload, generate or draw a map; place start and goal; run
// planners (or a priority) through POST /v1/plan; draw each path; compare in a table.

import * as api from "./api.js";
import { Grid, parseCell, randomGrid, wallGrid } from "./grid.js";
import { COLOURS, MapView, drawMarker, drawPath } from "./view.js";

const $ = (id) => document.getElementById(id);
const fmt = (v, digits = 3) => (v === null || v === undefined ? "-" : Number(v).toFixed(digits));

export class PlanView {
  constructor(status) {
    this.status = status;
    this.grid = null;
    this.mapId = null;  // the stored map the grid is, while unedited
    this.start = null;
    this.goal = null;
    this.replies = [];  // [{planner, colour, reply}]
    this.planners = [];
    this.view = new MapView($("plan-canvas"), {
      onCell: (x, y, phase) => this._cell(x, y, phase),
    });
    this.view.tool = "start";
    this.view.layers.push((ctx, view) => this._drawLayers(ctx, view));
    this._wire();
  }

  async init() {
    const planners = await api.get("/v1/planners");
    this.planners = planners.planners || planners;
    const list = $("planner-list");
    const nav = $("nav-planner");
    for (const p of this.planners) {
      const label = document.createElement("label");
      const box = document.createElement("input");
      box.type = "checkbox";
      box.value = p.name;
      box.checked = ["astar", "jps", "dstar_lite"].includes(p.name);
      label.append(box, ` ${p.name}`);
      label.title = `${p.family}: ${p.description || ""}`;
      list.append(label);
      const option = new Option(p.name, p.name, false, p.name === "dstar_lite");
      nav.append(option);
    }
    const schema = await api.get("/openapi.json");
    const props = schema.components.schemas.PlanRequest.properties;
    const options = (id, ref) => {
      const name = (ref.$ref || (ref.allOf || [{}])[0].$ref || "").split("/").pop();
      const values = (schema.components.schemas[name] || {}).enum || [ref.default];
      for (const v of values) $(id).append(new Option(v, v, false, v === ref.default));
    };
    options("movement", props.movement);
    options("heuristic", props.heuristic);
    await this.refreshMaps();
  }

  async refreshMaps(selected) {
    const page = await api.get("/v1/maps?limit=1000");
    const select = $("map-select");
    select.length = 1;
    for (const m of page.items) {
      const label = `${m.name || m.id.slice(0, 12)} (${m.width}x${m.height})`;
      select.append(new Option(label, m.id, false, m.id === selected));
    }
  }

  async openMap(id) {
    const m = await api.get(`/v1/maps/${encodeURIComponent(id)}?grid=bits`);
    this.setGrid(Grid.fromBits(m.width, m.height, m.grid.bits), id, m.name);
    $("map-select").value = id;
  }

  setGrid(grid, mapId = null, name = null) {
    this.grid = grid;
    this.mapId = mapId;
    this.replies = [];
    this._clearResults();
    if (this.start && !grid.inBounds(...this.start)) this.setStart(null);
    if (this.goal && !grid.inBounds(...this.goal)) this.setGoal(null);
    this.view.setGrid(grid);
    if (name !== null) $("map-name").value = name || "";
    this._info();
  }

  setStart(cell) { this.start = cell; $("start").value = cell ? cell.join(",") : ""; this.view.redraw(); }
  setGoal(cell) { this.goal = cell; $("goal").value = cell ? cell.join(",") : ""; this.view.redraw(); }

  _info() {
    const g = this.grid;
    let blocked = 0;
    for (const c of g.cells) blocked += c;
    const where = this.mapId ? `stored map ${this.mapId.slice(0, 12)}...` : "not stored";
    $("map-info").textContent =
      `${g.width} x ${g.height}, density ${(blocked / g.cells.length).toFixed(3)}, ${where}`;
  }

  _wire() {
    $("map-select").addEventListener("change", (e) => {
      if (e.target.value) this.status.run("Loading the map", () => this.openMap(e.target.value));
    });
    $("map-file").addEventListener("change", (e) => {
      const file = e.target.files[0];
      if (file) this.status.run(`Uploading ${file.name}`, () => this.upload(file));
    });
    $("gen-run").addEventListener("click", () => this.generate());
    $("map-save").addEventListener("click", () => this.status.run("Saving", () => this.save()));
    $("map-clear").addEventListener("click", () => {
      if (!this.grid) return;
      this.grid.cells.fill(0);
      this._edited();
      this.view.paintCells();
    });
    $("view-fit").addEventListener("click", () => this.view.fit());
    $("plan-run").addEventListener("click", () => this.status.run("Planning", () => this.run()));
    for (const [id, set] of [["start", (c) => this.setStart(c)], ["goal", (c) => this.setGoal(c)]]) {
      $(id).addEventListener("change", (e) => {
        const cell = parseCell(e.target.value);
        if (cell) set(cell);
        else this.status.error(`${id} must be X,Y (two integers), got "${e.target.value}"`);
      });
    }
    for (const button of document.querySelectorAll("[data-tool]")) {
      button.addEventListener("click", () => this.setTool(button.dataset.tool));
    }
    const keys = { s: "start", g: "goal", w: "wall", e: "erase", p: "pan" };
    $("plan-canvas").addEventListener("keydown", (e) => {
      if (keys[e.key]) this.setTool(keys[e.key]);
    });
    $("plan-canvas").addEventListener("cellhover", (e) => {
      $("cursor").textContent = e.detail ? `cell ${e.detail[0]},${e.detail[1]}` : "";
    });
  }

  setTool(tool) {
    this.view.tool = tool;
    for (const b of document.querySelectorAll("[data-tool]")) {
      b.setAttribute("aria-pressed", String(b.dataset.tool === tool));
    }
  }

  _cell(x, y, phase) {
    const tool = this.view.tool;
    if (phase === "up") return;
    if (tool === "start" && phase === "down") this.setStart([x, y]);
    else if (tool === "goal" && phase === "down") this.setGoal([x, y]);
    else if (tool === "wall" || tool === "erase") {
      const value = tool === "wall";
      if (this.grid.blocked(x, y) === value) return;
      this.grid.set(x, y, value);
      this._edited();
      this.view.paintCell(x, y);
    }
  }

  _edited() {
    if (this.mapId) { this.mapId = null; $("map-select").value = ""; }
    this._info();
  }

  async upload(file) {
    const text = await file.text();
    const stored = await api.postText("/v1/maps", text, file.name);
    await this.refreshMaps(stored.id);
    await this.openMap(stored.id);
    return `Stored ${file.name} as map ${stored.id.slice(0, 12)}...`;
  }

  generate() {
    const kind = $("gen-kind").value;
    const grid = kind === "walls"
      ? wallGrid(Number($("gen-walls").value), Number($("gen-wall-length").value))
      : randomGrid(Number($("gen-size").value), Number($("gen-density").value),
        Number($("gen-seed").value));
    this.setGrid(grid, null, "");
    if (kind === "walls") { this.setStart([1, 1]); this.setGoal([29, 69]); }
    this.status.ok(`Generated a ${grid.width} x ${grid.height} grid`);
  }

  async save() {
    if (!this.grid) throw new Error("no map to save: choose, upload, generate or draw one");
    const body = { ...this.grid.spec(), name: $("map-name").value || null };
    const stored = await api.post("/v1/maps", body);
    this.mapId = stored.id;
    await this.refreshMaps(stored.id);
    this._info();
    return `Saved as map ${stored.id.slice(0, 12)}...`;
  }

  // The request body for one plan, as the API takes it.
  request(extra) {
    if (!this.grid) throw new Error("choose, upload, generate or draw a map first");
    if (!this.start || !this.goal) throw new Error("place the start and the goal first");
    return {
      ...(this.mapId ? { map_id: this.mapId } : { grid: this.grid.spec() }),
      start: { x: this.start[0], y: this.start[1] },
      goal: { x: this.goal[0], y: this.goal[1] },
      movement: $("movement").value,
      heuristic: $("heuristic").value,
      measure_memory: true,
      ...extra,
    };
  }

  selectedPlanners() {
    return [...document.querySelectorAll("#planner-list input:checked")].map((b) => b.value);
  }

  setPlanners(names) {
    for (const b of document.querySelectorAll("#planner-list input")) b.checked = names.includes(b.value);
  }

  async run() {
    const priority = $("priority").value;
    const names = priority ? [] : this.selectedPlanners();
    if (!priority && names.length === 0) throw new Error("tick at least one planner, or pick a priority");
    const jobs = priority ? [{ priority }] : names.map((planner) => ({ planner }));
    const replies = [];
    for (const job of jobs) replies.push(await api.post("/v1/plan", this.request(job)));
    // The optimum from an optimal planner (Dijkstra), unless one already ran.
    const optimal = new Set(this.planners.filter((p) => p.family === "optimal").map((p) => p.name));
    let ref = replies.find((r) => optimal.has(r.planner) && r.status !== "budget_exhausted");
    if (!ref && optimal.size) {
      const name = optimal.has("dijkstra") ? "dijkstra" : [...optimal][0];
      ref = await api.post("/v1/plan", this.request({ planner: name, measure_memory: false }));
    }
    const optimum = ref ? (ref.status === "found" ? ref.metrics.path_cost : null) : undefined;
    this.replies = replies.map((reply, i) => ({ planner: reply.planner, colour: COLOURS[i % 10], reply }));
    this._table(optimum);
    this._selection(replies[0].selection);
    this.view.redraw();
    return `${replies.length} plan${replies.length > 1 ? "s" : ""} done`;
  }

  _clearResults() {
    $("results").hidden = true;
    $("results").tBodies[0].replaceChildren();
    $("legend").replaceChildren();
    $("selection").replaceChildren();
  }

  _table(optimum) {
    const body = $("results").tBodies[0];
    body.replaceChildren();
    $("legend").replaceChildren();
    for (const { planner, colour, reply } of this.replies) {
      const m = reply.metrics;
      const tr = body.insertRow();
      tr.dataset.planner = planner;
      tr.dataset.pathCost = m.path_cost === null ? "" : String(m.path_cost);
      tr.dataset.status = reply.status;
      const reached = optimum !== undefined && optimum !== null && m.path_cost !== null
        && Math.abs(m.path_cost - optimum) <= 1e-9 * Math.max(1, optimum);
      const cells = [planner, reply.status, fmt(m.path_cost, 4), m.path_length,
        fmt(m.solving_time_ms), fmt(m.memory_kb, 1), m.expansions,
        optimum === undefined ? "?" : optimum === null ? "no path" : fmt(optimum, 4)];
      cells.forEach((text, i) => {
        const td = tr.insertCell();
        if (i === 0) {
          const swatch = document.createElement("i");
          swatch.style.cssText = `display:inline-block;width:.8em;height:.8em;margin-right:.4em;background:${colour}`;
          td.append(swatch);
        }
        if (i === 2 && reached) {
          const b = document.createElement("b");
          b.textContent = text;
          td.append(b);
        } else td.append(String(text));
      });
      const item = document.createElement("span");
      item.innerHTML = `<i style="background:${colour}"></i>`;
      item.append(`${planner} (${reply.status})`);
      $("legend").append(item);
    }
    $("results").hidden = false;
  }

  _selection(selection) {
    const box = $("selection");
    box.replaceChildren();
    if (!selection || selection.method !== "selector") return;
    const dl = document.createElement("dl");
    const add = (k, v) => {
      const dt = document.createElement("dt"); dt.textContent = k;
      const dd = document.createElement("dd"); dd.textContent = v;
      dl.append(dt, dd);
    };
    add("selector", `${selection.selector} for ${selection.priority}`);
    add("picked", this.replies[0].planner);
    add("rule", selection.rule);
    add("features", Object.entries(selection.features).map(([k, v]) => `${k} ${fmt(v)}`).join(", "));
    if (Object.keys(selection.thresholds).length) {
      add("thresholds", Object.entries(selection.thresholds).map(([k, v]) => `${k} ${v}`).join(", "));
    }
    add("alternatives", selection.alternatives.join(", ") || "none");
    const h = document.createElement("h2");
    h.textContent = "The selector's pick";
    box.append(h, dl);
  }

  _drawLayers(ctx, view) {
    const drawn = {};
    // Widest first, so paths that share cells still show every colour.
    const n = this.replies.length;
    this.replies.forEach(({ planner, colour, reply }, i) => {
      drawPath(ctx, view, reply.path, colour, 2.5 * (n - i));
      drawn[planner] = reply.path;
    });
    // What was drawn, for black-box tests that compare it with the API's answer.
    view.canvas.dataset.paths = JSON.stringify(drawn);
    drawMarker(ctx, view, this.start, "#2f9e44", "S");
    drawMarker(ctx, view, this.goal, "#c92a2a", "G");
  }
}
