// A/B profile of temporal-PCSS builds (docs/shadows/temporal.md, "Measuring on a shared machine"): one
// page per build and strategy in ONE browser, frames interleaved, so that other work on the machine slows
// every variant alike. Per page: the mean frame time the page measures, and the CPU time the GPU process
// spent meanwhile, split by thread (SwiftShader's workers "Thread<NN>" shade; what runs elsewhere, such
// as blits on the queue thread, cannot spread over the cores). CPU time does not grow when other
// processes take the cores, so its ratios hold where wall-clock ratios swing with the load.
// Usage: node tests/temporal-ab.mjs --dist DIR[,DIR...] [--scene static] [--strategies pcss,tiled-refresh]
//        [--frames 20] [--warmup 5] [--width 640] [--height 360]      (DIRs: builds, vite build --outDir)
import { readFileSync, readdirSync } from "node:fs";
import { launchChromium } from "./lib/browser.mjs";
import { serveDist } from "./lib/serve-dist.mjs";

const args = Object.fromEntries(process.argv.slice(2).reduce((pairs, a, i, all) =>
  a.startsWith("--") ? [...pairs, [a.slice(2), all[i + 1]]] : pairs, []));
if (!args.dist) {
  console.error("usage: node tests/temporal-ab.mjs --dist DIR[,DIR...] [--scene NAME] [--strategies A,B] [--frames N]");
  process.exit(2);
}
const dists = args.dist.split(",");
const scene = args.scene ?? "static";
const strategies = (args.strategies ?? "pcss,tiled-refresh").split(",");
const frames = Number(args.frames ?? 20), warmup = Number(args.warmup ?? 5);
const size = { width: Number(args.width ?? 640), height: Number(args.height ?? 360), mapSize: 512 };

const read = (path) => readFileSync(path, "utf8");
const parentOf = (pid) => { const stat = read(`/proc/${pid}/stat`); return Number(stat.slice(stat.lastIndexOf(")") + 2).split(" ")[1]); };

/** This script's descendant processes. */
function descendants() {
  const all = readdirSync("/proc").filter((p) => /^\d+$/.test(p)).map(Number);
  const parents = new Map(all.flatMap((p) => { try { return [[p, parentOf(p)]]; } catch { return []; } }));
  const mine = new Set([process.pid]);
  for (let grew = true; grew;) {
    grew = false;
    for (const [p, parent] of parents) if (!mine.has(p) && mine.has(parent)) { mine.add(p); grew = true; }
  }
  mine.delete(process.pid);
  return [...mine];
}

/** CPU nanoseconds so far of each thread of `pid`, by thread id, with the thread's name. */
function threads(pid) {
  const result = new Map();
  for (const tid of readdirSync(`/proc/${pid}/task`)) {
    try { result.set(tid, { name: read(`/proc/${pid}/task/${tid}/comm`).trim(), ns: Number(read(`/proc/${pid}/task/${tid}/schedstat`).split(" ")[0]) }); } catch { /* ended */ }
  }
  return result;
}

const browser = await launchChromium();
const servers = [], pages = [];
try {
  for (const [k, dist] of dists.entries()) {
    const server = await serveDist(dist);
    servers.push(server);
    for (const name of strategies) {
      const page = await browser.newPage();
      page.on("pageerror", (e) => console.log(`page error (${dist}): ${e.message}`));
      await page.goto(`${server.url}/bench/temporal.html`);
      await page.waitForFunction(() => window.temporal?.ready, null, { timeout: 30000 });
      const spec = name === "pcss" ? { name } : { name, errorControl: name };
      await page.evaluate((s) => window.temporal.setup(s), { scene, ...size, strategies: [spec] });
      pages.push({ label: `${k} ${name}`, page, name, wall: 0, cpu: new Map() });
    }
  }
  const gpu = descendants().find((p) => { try { return read(`/proc/${p}/cmdline`).includes("--type=gpu-process"); } catch { return false; } });
  if (gpu === undefined) throw new Error("no GPU process found under this browser");
  for (let f = -warmup; f < frames; f++) {
    for (let i = 0; i < pages.length; i++) {
      const p = pages[(i + f + 100 * pages.length) % pages.length];   // the order rotates per frame
      const before = threads(gpu);
      const times = await p.page.evaluate((frame) => window.temporal.frame(frame), f);
      if (f < 0) continue;
      p.wall += times[p.name];
      for (const [tid, { name, ns }] of threads(gpu)) {
        const key = name.startsWith("Thread<") ? "workers" : "other threads";
        p.cpu.set(key, (p.cpu.get(key) ?? 0) + (ns - (before.get(tid)?.ns ?? 0)) / 1e6);
      }
    }
  }
  const first = pages[0];
  const total = (p) => [...p.cpu.values()].reduce((a, b) => a + b, 0);
  for (const p of pages) {
    const split = [...p.cpu].map(([k, ms]) => `${k} ${(ms / frames).toFixed(1)}`).join(", ");
    console.log(`${p.label.padEnd(20)} wall ${(p.wall / frames).toFixed(1)} ms (${(first.wall / p.wall).toFixed(2)}x of the first)  ` +
      `GPU-process CPU ${(total(p) / frames).toFixed(1)} ms (${(total(first) / total(p)).toFixed(2)}x): ${split}`);
  }
} finally {
  await browser.close();
  for (const s of servers) await s.close();
}
