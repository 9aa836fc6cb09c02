// The operator page: plain JavaScript over the server's API (/api/v1) and its events.
"use strict";
const api = "/api/v1";
const tokenInput = document.getElementById("token");
tokenInput.value = localStorage.getItem("granular-token") || "";
tokenInput.addEventListener("change", () => localStorage.setItem("granular-token", tokenInput.value));
const auth = () => ({ "Authorization": "Bearer " + tokenInput.value, "Content-Type": "application/json" });
let trace = [];   // [t_s, mass_mg] of the running job
let current = null;

function cell(text) { const td = document.createElement("td"); td.textContent = text; return td; }

async function refreshJobs() {
  const jobs = await (await fetch(api + "/jobs")).json();
  const body = document.querySelector("#queue tbody");
  body.replaceChildren();
  for (const j of jobs.filter(j => j.state === "queued" || j.state === "running")) {
    const tr = document.createElement("tr");
    tr.append(cell(j.id), cell(j.sample_id), cell(j.target_mg + " mg"), cell(j.state));
    const td = document.createElement("td");
    if (j.state === "queued") {
      const b = document.createElement("button");
      b.textContent = "cancel";
      b.onclick = async () => { await fetch(api + "/jobs/" + j.id, { method: "DELETE", headers: auth() }); refreshJobs(); };
      td.append(b);
    }
    tr.append(td);
    body.append(tr);
  }
}

async function refreshRecords() {
  const records = await (await fetch(api + "/records")).json();
  const body = document.querySelector("#records tbody");
  body.replaceChildren();
  for (const r of records.slice(-50).reverse()) {
    const tr = document.createElement("tr");
    tr.append(cell(r.id), cell(r.sample_id), cell(r.target_mg + " mg"),
              cell(r.dispensed_mg === null ? "-" : r.dispensed_mg.toFixed(2) + " mg"),
              cell(r.within_tolerance ? "yes" : "no"), cell(r.outcome), cell(r.ended_at));
    body.append(tr);
  }
}

async function refreshStatus() {
  const s = await (await fetch(api + "/status")).json();
  document.getElementById("cell").textContent = `${s.cell.name} (${s.cell.kind}), ${s.cell.material}, worker ${s.worker}`;
  current = s.current_job;
  document.getElementById("current").textContent = current
    ? `job ${current.id} ${current.sample_id}: ${current.target_mg} mg, phase ${s.phase || "-"}` : "none";
}

function drawPlot() {
  const c = document.getElementById("plot"), g = c.getContext("2d");
  g.clearRect(0, 0, c.width, c.height);
  if (trace.length < 2) return;
  const t0 = trace[0][0], t1 = trace[trace.length - 1][0];
  const ms = trace.map(p => p[1]);
  const lo = Math.min(...ms), hi = Math.max(...ms) + 1e-6;
  const x = t => (t - t0) / Math.max(t1 - t0, 1e-6) * c.width;
  const y = m => c.height - (m - lo) / (hi - lo) * (c.height - 10) - 5;
  if (current) {  // the source must lose the target +/- the tolerance: its band
    const start = ms[0], tol = current.tolerance_mg;
    g.fillStyle = "rgba(40,160,80,0.2)";
    g.fillRect(0, y(start - current.target_mg + tol), c.width, y(start - current.target_mg - tol) - y(start - current.target_mg + tol));
  }
  g.strokeStyle = "#23313f";
  g.beginPath();
  trace.forEach((p, i) => (i ? g.lineTo(x(p[0]), y(p[1])) : g.moveTo(x(p[0]), y(p[1]))));
  g.stroke();
}

document.getElementById("add").addEventListener("submit", async e => {
  e.preventDefault();
  const f = new FormData(e.target), body = {};
  for (const [k, v] of f.entries()) {
    if (v === "") continue;
    body[k] = ["target_mg", "tolerance_mg"].includes(k) ? Number(v) : k === "target_position" ? parseInt(v, 10) : v;
  }
  const res = await fetch(api + "/jobs", { method: "POST", headers: auth(), body: JSON.stringify(body) });
  const answer = await res.json();
  document.getElementById("form-error").textContent = res.ok ? "" : `${answer.field || ""}: ${answer.error}`;
  refreshJobs();
});

document.getElementById("stop").addEventListener("click", () => fetch(api + "/stop", { method: "POST", headers: auth() }));

const events = new EventSource(api + "/events");
events.addEventListener("job", e => {
  const j = JSON.parse(e.data);
  if (j.state === "running") trace = [];
  refreshJobs(); refreshStatus(); refreshRecords();
});
events.addEventListener("phase", () => refreshStatus());
events.addEventListener("scale", e => {
  const s = JSON.parse(e.data);
  trace.push([s.t_s, s.mass_mg]);
  if (trace.length > 4000) trace.shift();
  drawPlot();
});
events.addEventListener("joints", e => {
  const q = JSON.parse(e.data).joints_deg;
  document.getElementById("joints").textContent = "joints: " + q.map(v => v.toFixed(1)).join(", ") + " deg";
});
// The newest frame perception analysed, with its overlay (clusters, strokes, scoop path).
function showFrame(url, info) {
  const img = document.getElementById("camera");
  img.onload = () => { img.hidden = false; document.getElementById("camera-none").hidden = true; };
  img.src = url;
  document.getElementById("camera-info").textContent = info;
}
events.addEventListener("camera", e => {
  const f = JSON.parse(e.data);
  showFrame(f.url, `#${f.seq}, score ${f.score.toFixed(2)}, covered ${(100 * f.covered_fraction).toFixed(0)} %`);
});
// A frame perceived before the page was opened (a 404 before the first leaves it hidden).
showFrame(api + "/camera/latest.png?seq=" + Date.now(), "");
refreshJobs(); refreshStatus(); refreshRecords();
