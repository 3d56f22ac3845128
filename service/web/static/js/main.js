// The page's entry point: tabs, the status line, and the URL contract
//   /?map_id=ID&start=X,Y&goal=X,Y&planners=a,b   (or &priority=P)
// which opens the stored map, places the markers and runs the plan; &view=bench or
// &view=navigate opens that view (with &sweep=ID, that sweep).

import { parseCell } from "./grid.js";
import { PlanView } from "./plan.js";

const $ = (id) => document.getElementById(id);

// One status line for every view: what is running, what came out, what went wrong.
// The page is busy while any task runs: a plan that ends while an episode still
// runs must not mark the page idle.
const status = {
  running: 0,
  show(text, error = false) {
    $("status").textContent = text;
    $("status").classList.toggle("error", error);
    document.body.dataset.busy = this.running > 0 ? "true" : "false";
  },
  ok(text) { this.show(text); },
  error(text) { this.show(text, true); },
  async run(what, task) {
    this.running += 1;
    document.body.dataset.busy = "true";
    $("status").textContent = `${what}...`;
    $("status").classList.remove("error");
    let done;
    try {
      done = await task();
    } catch (err) {
      this.running -= 1;
      this.error(`${what} failed: ${err.message}`);
      return false;
    }
    this.running -= 1;
    this.ok(typeof done === "string" ? done : `${what}: done`);
    return true;
  },
};

const views = {
  plan: null,
  navigate: null,
  bench: null,
};

async function showTab(name) {
  for (const tab of document.querySelectorAll('[role="tab"]')) {
    const on = tab.id === `tab-${name}`;
    tab.setAttribute("aria-selected", String(on));
    tab.tabIndex = on ? 0 : -1;
    $(tab.getAttribute("aria-controls")).hidden = !on;
  }
  if (name === "navigate" && !views.navigate) {
    const { NavigateView } = await import("./navigate.js");
    views.navigate = new NavigateView(status, views.plan);
  }
  if (name === "bench" && !views.bench) {
    const { BenchView } = await import("./bench.js");
    views.bench = new BenchView(status);
    await status.run("Loading the sweeps", () => views.bench.init());
  }
  if (name === "navigate") views.navigate.shown();
}

function wireTabs() {
  const tabs = [...document.querySelectorAll('[role="tab"]')];
  tabs.forEach((tab, i) => {
    tab.addEventListener("click", () => showTab(tab.id.slice(4)));
    tab.addEventListener("keydown", (e) => {  // arrow keys move between tabs
      const d = e.key === "ArrowRight" ? 1 : e.key === "ArrowLeft" ? -1 : 0;
      if (!d) return;
      const next = tabs[(i + d + tabs.length) % tabs.length];
      next.focus();
      showTab(next.id.slice(4));
    });
  });
}

async function fromUrl(plan, mapId) {
  const q = new URLSearchParams(location.search);
  await plan.openMap(mapId);
  const start = parseCell(q.get("start")), goal = parseCell(q.get("goal"));
  if (start) plan.setStart(start);
  if (goal) plan.setGoal(goal);
  if (q.get("priority")) $("priority").value = q.get("priority");
  else if (q.get("planners")) plan.setPlanners(q.get("planners").split(",").map((s) => s.trim()));
  if (start && goal) return plan.run();
  return "Map opened";
}

async function main() {
  wireTabs();
  views.plan = new PlanView(status);
  const ready = await status.run("Loading planners and maps", () => views.plan.init());
  const q = new URLSearchParams(location.search);
  if (ready && q.get("view")) await showTab(q.get("view"));
  if (ready && q.get("map_id")) {
    await status.run("Opening the link", () => fromUrl(views.plan, q.get("map_id")));
  } else if (ready && !q.get("view")) {
    status.ok(`Ready: ${views.plan.planners.length} planners. Choose, upload, generate or draw a map.`);
  }
  document.body.dataset.ready = "true";
}

main();
