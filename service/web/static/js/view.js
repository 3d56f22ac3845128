// A zoomable, pannable canvas view of a grid. The cells are painted once into an
// offscreen bitmap (one pixel a cell) and drawn scaled, so a 1024 x 1024 map pans
// and zooms as one image; paths and markers are drawn on top in cell coordinates.
// The canvas carries data-view="scale,offsetX,offsetY" (CSS pixels) for black-box
// tests that click on cells.

const FREE = [255, 255, 255];
const BLOCKED = [31, 41, 51];

export class MapView {
  constructor(canvas, { onCell, onDraw } = {}) {
    this.canvas = canvas;
    this.ctx = canvas.getContext("2d");
    this.bitmap = document.createElement("canvas");
    this.grid = null;
    this.scale = 1;
    this.ox = 0;
    this.oy = 0;
    this.layers = [];  // functions (ctx, view) drawing in cell coordinates
    this.onCell = onCell;  // (x, y, phase: "down" | "drag" | "up", event) -> void
    this.onDraw = onDraw;
    this.panning = false;
    this.tool = "pan";
    this._frame = 0;
    new ResizeObserver(() => this._resize()).observe(canvas);
    canvas.addEventListener("wheel", (e) => this._wheel(e), { passive: false });
    canvas.addEventListener("pointerdown", (e) => this._down(e));
    canvas.addEventListener("pointermove", (e) => this._move(e));
    canvas.addEventListener("pointerup", (e) => this._up(e));
    canvas.addEventListener("pointercancel", (e) => this._up(e));
    canvas.addEventListener("keydown", (e) => this._key(e));
  }

  setGrid(grid, { fit = true } = {}) {
    this.grid = grid;
    this.paintCells();
    if (fit) this.fit();
    else this.redraw();
  }

  // Repaint the bitmap from the grid's bytes (or from a colour function per cell).
  paintCells(colour) {
    const { width, height, cells } = this.grid;
    this.bitmap.width = width;
    this.bitmap.height = height;
    const bctx = this.bitmap.getContext("2d");
    const image = bctx.createImageData(width, height);
    const px = image.data;
    for (let i = 0; i < cells.length; i++) {
      const c = colour ? colour(i) : cells[i] ? BLOCKED : FREE;
      px[4 * i] = c[0]; px[4 * i + 1] = c[1]; px[4 * i + 2] = c[2]; px[4 * i + 3] = 255;
    }
    bctx.putImageData(image, 0, 0);
    this.redraw();
  }

  paintCell(x, y) {
    const bctx = this.bitmap.getContext("2d");
    const c = this.grid.blocked(x, y) ? BLOCKED : FREE;
    bctx.fillStyle = `rgb(${c[0]},${c[1]},${c[2]})`;
    bctx.fillRect(x, y, 1, 1);
    this.redraw();
  }

  fit() {
    if (!this.grid) return;
    const w = this.canvas.clientWidth, h = this.canvas.clientHeight;
    this.scale = Math.min(w / this.grid.width, h / this.grid.height) * 0.98;
    this.ox = (w - this.grid.width * this.scale) / 2;
    this.oy = (h - this.grid.height * this.scale) / 2;
    this.redraw();
  }

  zoomAt(factor, cx, cy) {
    const s = Math.min(Math.max(this.scale * factor, 0.05), 80);
    this.ox = cx - ((cx - this.ox) * s) / this.scale;
    this.oy = cy - ((cy - this.oy) * s) / this.scale;
    this.scale = s;
    this.redraw();
  }

  cellAt(clientX, clientY) {
    const r = this.canvas.getBoundingClientRect();
    const x = Math.floor((clientX - r.left - this.ox) / this.scale);
    const y = Math.floor((clientY - r.top - this.oy) / this.scale);
    return this.grid && this.grid.inBounds(x, y) ? [x, y] : null;
  }

  redraw() {
    if (this._frame) return;
    this._frame = requestAnimationFrame(() => { this._frame = 0; this._draw(); });
  }

  _draw() {
    const { ctx, canvas } = this;
    const dpr = window.devicePixelRatio || 1;
    ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    ctx.clearRect(0, 0, canvas.width, canvas.height);
    canvas.dataset.view = `${this.scale},${this.ox},${this.oy}`;
    if (!this.grid) return;
    ctx.imageSmoothingEnabled = false;
    ctx.translate(this.ox, this.oy);
    ctx.scale(this.scale, this.scale);
    ctx.drawImage(this.bitmap, 0, 0);
    ctx.lineWidth = 1 / this.scale;
    ctx.strokeStyle = "#9aa5b1";
    ctx.strokeRect(0, 0, this.grid.width, this.grid.height);
    for (const layer of this.layers) layer(ctx, this);
    if (this.onDraw) this.onDraw();
  }

  _resize() {
    const dpr = window.devicePixelRatio || 1;
    const w = this.canvas.clientWidth, h = this.canvas.clientHeight;
    const first = this.canvas.width === 300 && this.canvas.height === 150;
    this.canvas.width = Math.max(1, Math.round(w * dpr));
    this.canvas.height = Math.max(1, Math.round(h * dpr));
    if (first) this.fit();
    else this.redraw();
  }

  _wheel(e) {
    e.preventDefault();
    const r = this.canvas.getBoundingClientRect();
    this.zoomAt(Math.exp(-e.deltaY * 0.0015), e.clientX - r.left, e.clientY - r.top);
  }

  _down(e) {
    if (!this.grid) return;
    this.canvas.setPointerCapture(e.pointerId);
    if (this.tool === "pan" || e.button === 1 || e.shiftKey) {
      this.panning = { x: e.clientX, y: e.clientY, ox: this.ox, oy: this.oy };
      return;
    }
    const cell = this.cellAt(e.clientX, e.clientY);
    this.drawing = true;
    if (cell && this.onCell) this.onCell(cell[0], cell[1], "down", e);
  }

  _move(e) {
    if (this.panning) {
      this.ox = this.panning.ox + e.clientX - this.panning.x;
      this.oy = this.panning.oy + e.clientY - this.panning.y;
      this.redraw();
      return;
    }
    const cell = this.grid ? this.cellAt(e.clientX, e.clientY) : null;
    if (this.drawing && cell && this.onCell) this.onCell(cell[0], cell[1], "drag", e);
    this.canvas.dispatchEvent(new CustomEvent("cellhover", { detail: cell }));
  }

  _up(e) {
    if (this.drawing && this.onCell) this.onCell(-1, -1, "up", e);
    this.panning = false;
    this.drawing = false;
  }

  _key(e) {
    const step = 40;
    const w = this.canvas.clientWidth / 2, h = this.canvas.clientHeight / 2;
    const moves = { ArrowLeft: [step, 0], ArrowRight: [-step, 0], ArrowUp: [0, step],
      ArrowDown: [0, -step] };
    if (moves[e.key]) {
      this.ox += moves[e.key][0]; this.oy += moves[e.key][1]; this.redraw();
    } else if (e.key === "+" || e.key === "=") this.zoomAt(1.25, w, h);
    else if (e.key === "-") this.zoomAt(0.8, w, h);
    else if (e.key === "0") this.fit();
    else return;
    e.preventDefault();
  }
}

// A path as a polyline through cell centres.
export function drawPath(ctx, view, path, colour, width = 2) {
  if (!path || path.length === 0) return;
  ctx.save();
  ctx.strokeStyle = colour;
  ctx.lineJoin = "round";
  ctx.lineCap = "round";
  ctx.lineWidth = Math.max(width / view.scale, 0.15);
  ctx.beginPath();
  ctx.moveTo(path[0][0] + 0.5, path[0][1] + 0.5);
  for (let i = 1; i < path.length; i++) ctx.lineTo(path[i][0] + 0.5, path[i][1] + 0.5);
  if (path.length === 1) ctx.lineTo(path[0][0] + 0.5, path[0][1] + 0.5);
  ctx.stroke();
  ctx.restore();
}

export function drawMarker(ctx, view, cell, colour, label) {
  if (!cell) return;
  const r = Math.max(0.5, 7 / view.scale);
  ctx.save();
  ctx.fillStyle = colour;
  ctx.strokeStyle = "#fff";
  ctx.lineWidth = 1.5 / view.scale;
  ctx.beginPath();
  ctx.arc(cell[0] + 0.5, cell[1] + 0.5, r, 0, 2 * Math.PI);
  ctx.fill();
  ctx.stroke();
  if (label && r * view.scale >= 6) {
    ctx.fillStyle = "#fff";
    ctx.font = `bold ${1.2 * r}px system-ui`;
    ctx.textAlign = "center";
    ctx.textBaseline = "middle";
    ctx.fillText(label, cell[0] + 0.5, cell[1] + 0.55);
  }
  ctx.restore();
}

// Distinct colours for up to ten planners (Tableau 10).
export const COLOURS = ["#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f", "#edc948",
  "#b07aa1", "#ff9da7", "#9c755f", "#bab0ac"];
