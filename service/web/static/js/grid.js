// A grid on the page: width, height and one byte per cell (1 = blocked), with the
// API's bit-packed base64 (row-major, most significant bit first) both ways.

export class Grid {
  constructor(width, height, cells) {
    this.width = width;
    this.height = height;
    this.cells = cells || new Uint8Array(width * height);
  }

  static fromBits(width, height, bits) {
    const raw = atob(bits);
    const cells = new Uint8Array(width * height);
    for (let i = 0; i < cells.length; i++) {
      cells[i] = (raw.charCodeAt(i >> 3) >> (7 - (i & 7))) & 1;
    }
    return new Grid(width, height, cells);
  }

  toBits() {
    const bytes = new Uint8Array((this.cells.length + 7) >> 3);
    for (let i = 0; i < this.cells.length; i++) {
      if (this.cells[i]) bytes[i >> 3] |= 0x80 >> (i & 7);
    }
    let text = "";
    for (let i = 0; i < bytes.length; i += 0x8000) {
      text += String.fromCharCode.apply(null, bytes.subarray(i, i + 0x8000));
    }
    return btoa(text);
  }

  spec() {
    return { width: this.width, height: this.height, bits: this.toBits() };
  }

  inBounds(x, y) { return x >= 0 && y >= 0 && x < this.width && y < this.height; }
  blocked(x, y) { return this.cells[y * this.width + x] === 1; }
  set(x, y, value) { this.cells[y * this.width + x] = value ? 1 : 0; }
  clone() { return new Grid(this.width, this.height, this.cells.slice()); }
}

// Deterministic in the seed (mulberry32), so a seed gives the same grid on any browser.
function rng(seed) {
  let a = seed >>> 0;
  return () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
}

// A size x size grid with exactly round(density * size^2) blocked cells.
export function randomGrid(size, density, seed) {
  const grid = new Grid(size, size);
  const n = grid.cells.length;
  const order = Array.from({ length: n }, (_, i) => i);
  const next = rng(seed);
  const blocked = Math.round(density * n);
  for (let i = 0; i < blocked; i++) {  // partial Fisher-Yates
    const j = i + Math.floor(next() * (n - i));
    [order[i], order[j]] = [order[j], order[i]];
    grid.cells[order[i]] = 1;
  }
  return grid;
}

// The paper's personalised grid as DESIGN.md reads it: 31 x 71 with a one-cell
// border, horizontal walls on y = 10, 20, ... anchored alternately left and right.
export function wallGrid(walls, length) {
  const grid = new Grid(31, 71);
  for (let x = 0; x < 31; x++) { grid.set(x, 0, 1); grid.set(x, 70, 1); }
  for (let y = 0; y < 71; y++) { grid.set(0, y, 1); grid.set(30, y, 1); }
  for (let k = 0; k < walls; k++) {
    const y = 10 * (k + 1);
    for (let i = 0; i < length; i++) grid.set(k % 2 === 0 ? 1 + i : 29 - i, y, 1);
  }
  return grid;
}

export function parseCell(text) {
  const m = /^\s*(-?\d+)\s*,\s*(-?\d+)\s*$/.exec(text || "");
  return m ? [Number(m[1]), Number(m[2])] : null;
}
