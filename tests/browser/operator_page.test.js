// The operator page in a real browser: Debian's chromium, headless, driven by playwright-core
// over the DevTools protocol, against a real `granular serve` on the simulated cell with a
// rack of vials (host/supervisor/cells/simulated-rack.yaml) and a store trained beforehand
// with `granular train`. Through the page only (the form, the buttons): a job is queued,
// runs, and lands in the records within its tolerance; the scale plot and the camera frame
// are drawn; a second job is stopped with the STOP button and ends `aborted`. Screenshots of
// each stage are kept in the output directory.
//
// Environment (set by tests/browser/CMakeLists.txt):
//   GRANULAR        the granular binary
//   RACK_CELL       the cell file
//   CHROMIUM        the browser (default /usr/bin/chromium)
//   NODE_MODULES    where `npm ci` put playwright-core
//   OUT_DIR         scratch and screenshots (emptied first)
//   TRAIN_TRIALS    training cycles for `granular train` (default 12: enough trials for both models to be fitted)
"use strict";
const { spawn, spawnSync } = require("node:child_process");
const fs = require("node:fs");
const path = require("node:path");
const readline = require("node:readline");
const { chromium } = require(path.join(process.env.NODE_MODULES, "playwright-core"));

const granular = process.env.GRANULAR;
const cellFile = process.env.RACK_CELL;
const outDir = process.env.OUT_DIR;
const trials = process.env.TRAIN_TRIALS || "12";
const started = Date.now();
// The run logs of `granular train` and `serve` go to the state directory: the output's.
const env = { ...process.env, XDG_STATE_HOME: path.join(outDir, "state-home") };

function log(line) {
  console.log(`[${((Date.now() - started) / 1000).toFixed(1)} s] ${line}`);
}

function fail(message) {
  throw new Error(message);
}

/// Waits for `predicate` (a function returning a truthy value or a promise of one) to hold.
async function until(what, predicate, timeoutMs) {
  const end = Date.now() + timeoutMs;
  for (;;) {
    const value = await predicate();
    if (value) return value;
    if (Date.now() > end) fail(`timed out after ${timeoutMs / 1000} s waiting for ${what}`);
    await new Promise(r => setTimeout(r, 100));
  }
}

/// `granular serve` on a free port; resolves with its URL once it printed it.
function startServer(store, tokenFile) {
  const child = spawn(granular, ["serve", "--cell", cellFile, "--store", store, "--token-file",
                                 tokenFile, "--listen", "127.0.0.1:0", "--container", "3000",
                                 // paced as a person watching would see it, 10 s a second: a
                                 // dose then runs for seconds, long enough to press STOP in
                                 // (unpaced, a dose of 100 simulated seconds took 2 s)
                                 "--sim-rate", "10"],
                      { stdio: ["ignore", "pipe", "pipe"], env });
  const serverLog = fs.createWriteStream(path.join(outDir, "serve.log"));
  child.stderr.pipe(serverLog);
  return new Promise((resolve, reject) => {
    const lines = readline.createInterface({ input: child.stdout });
    lines.on("line", line => {
      serverLog.write(line + "\n");
      const m = line.match(/https?:\/\/[^\s]+/);
      if (m) resolve({ child, url: m[0] });
    });
    child.on("exit", code => reject(new Error(`granular serve exited (${code}) before it listened`)));
  });
}

async function main() {
  fs.rmSync(outDir, { recursive: true, force: true });
  fs.mkdirSync(outDir, { recursive: true });
  const store = path.join(outDir, "store.sqlite");
  const tokenFile = path.join(outDir, "state", "token");

  log(`granular train: ${trials} trials on the rack cell`);
  const train = spawnSync(granular, ["train", "--cell", cellFile, "--store", store, "--trials",
                                     trials, "--container", "3000"], { encoding: "utf8", env });
  fs.writeFileSync(path.join(outDir, "train.log"), train.stdout + train.stderr);
  if (train.status !== 0) fail(`granular train failed (${train.status}): ${train.stderr}`);

  const { child: server, url } = await startServer(store, tokenFile);
  log(`granular serve at ${url}`);
  const token = fs.readFileSync(tokenFile, "utf8").trim();
  const api = url.replace(/\/$/, "") + "/api/v1";
  const getJson = async p => (await fetch(api + p)).json();

  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || "/usr/bin/chromium",
    headless: true,
    // As root (CI) chromium refuses its sandbox.
    args: ["--no-sandbox", "--disable-dev-shm-usage"],
  });
  const shot = async (page, name) => {
    await page.screenshot({ path: path.join(outDir, name + ".png"), fullPage: true });
    log(`screenshot ${name}.png`);
  };
  try {
    const page = await browser.newPage({ viewport: { width: 1400, height: 1000 } });
    const pageErrors = [];
    page.on("pageerror", e => pageErrors.push(e.message));
    await page.goto(url);
    await until("the page's status line", async () =>
      (await page.textContent("#cell")).includes("worker idle"), 30000);
    await page.fill("#token", token);
    await shot(page, "1-idle");

    // The plot: pixels drawn on the canvas (blank before the first job).
    const inked = () => page.$eval("#plot", c => {
      const d = c.getContext("2d").getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let i = 3; i < d.length; i += 4) n += d[i] > 0 ? 1 : 0;
      return n;
    });
    if ((await inked()) !== 0) fail("the plot is drawn before any scale reading");
    if (!(await page.$eval("#camera", img => img.hidden))) fail("a camera frame before any job");

    // 1. A job through the form: it runs, the plot and the camera frame are drawn, and it
    //    lands in the records within its tolerance.
    await page.fill("#add [name=sample_id]", "VIAL-B1");
    await page.fill("#add [name=target_mg]", "60");
    await page.fill("#add [name=target_position]", "1");
    await page.fill("#add [name=operator]", "browser");
    await page.click("#add button[type=submit]");
    const first = await until("the first job in the store", async () =>
      (await getJson("/jobs")).find(j => j.sample_id === "VIAL-B1"), 10000);
    if ((await page.textContent("#form-error")).trim() !== "")
      fail("the form reported: " + (await page.textContent("#form-error")));
    await until("the scale plot to draw", async () => (await inked()) > 500, 60000);
    log(`plot drawn (${await inked()} pixels)`);
    await until("the camera frame", () =>
      page.$eval("#camera", img => !img.hidden && img.complete && img.naturalWidth > 0), 60000);
    const frame = await page.$eval("#camera", img => [img.naturalWidth, img.naturalHeight]);
    log(`camera frame ${frame[0]} x ${frame[1]} px: ${await page.textContent("#camera-info")}`);
    await shot(page, "2-running");
    const row = await until("the first job's record on the page", async () => {
      const rows = await page.$$eval("#records tbody tr", trs =>
        trs.map(tr => [...tr.children].map(td => td.textContent)));
      return rows.find(r => r[1] === "VIAL-B1");
    }, 90000);
    // id, sample, target, dispensed, within, outcome, ended
    log(`record: ${row.join(" | ")}`);
    const done = await getJson(`/jobs/${first.id}`);
    if (done.state !== "done") fail(`the first job ended ${done.state}: ${done.message}`);
    const dispensed = parseFloat(row[3]);
    if (!(Math.abs(dispensed - 60) <= done.tolerance_mg))
      fail(`the record shows ${row[3]}, outside 60 +/- ${done.tolerance_mg} mg`);
    if (row[4] !== "yes" || row[5] !== "done") fail(`the record reads ${row.join(" | ")}`);
    await shot(page, "3-first-done");
    // Opened afresh, the page shows the newest frame without waiting for an event.
    await page.reload();
    await until("the camera frame after a reload", () =>
      page.$eval("#camera", img => !img.hidden && img.complete && img.naturalWidth > 0), 10000);
    await page.fill("#token", token);

    // 2. A second job, stopped with the STOP button while it runs: aborted.
    await page.fill("#add [name=sample_id]", "VIAL-B2");
    await page.fill("#add [name=target_mg]", "180");
    await page.fill("#add [name=target_position]", "2");
    await page.click("#add button[type=submit]");
    await until("the second job to run, as the page shows", async () =>
      (await page.textContent("#current")).includes("VIAL-B2"), 30000);
    await page.click("#stop");
    log("STOP pressed");
    const second = await until("the second job to end", async () => {
      const j = (await getJson("/jobs")).find(x => x.sample_id === "VIAL-B2");
      return j && !["queued", "running"].includes(j.state) ? j : null;
    }, 60000);
    if (second.state !== "aborted") fail(`the stopped job ended ${second.state}: ${second.message}`);
    const abortedRow = await until("the aborted record on the page", async () => {
      const rows = await page.$$eval("#records tbody tr", trs =>
        trs.map(tr => [...tr.children].map(td => td.textContent)));
      return rows.find(r => r[1] === "VIAL-B2" && r[5] === "aborted");
    }, 10000);
    log(`record: ${abortedRow.join(" | ")}`);
    await shot(page, "4-stopped");
    if (pageErrors.length) fail("the page threw: " + pageErrors.join("; "));
  } finally {
    await browser.close();
    server.kill("SIGTERM");
  }
  log("passed");
}

main().then(() => process.exit(0), e => {
  console.error("FAILED: " + e.message);
  process.exit(1);
});
