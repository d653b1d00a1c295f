"use strict";
// One valve of fleet results: its windows' score against the threshold and residual rms
// over a chosen span (the whole record by default), decimated on the server to the
// chart's width; drag to zoom. A batch result: no alarm, no actions, no refresh.
(() => {
  const valve = document.body.dataset.valve;
  const base = "/api/valves/" + encodeURIComponent(valve);
  const { points, SPANS } = VW;
  const view = { span: "all", since: null, until: null };
  let first = null;
  let last = null;
  const label = document.getElementById("span-label");

  const zoom = (t0, t1) => { view.span = null; view.since = t0; view.until = t1; load(); };
  const reset = () => { if (!view.span) view.span = "all"; load(); };
  const score = new VWChart(document.getElementById("chart-score"), { onZoom: zoom, onReset: reset });
  const rms = new VWChart(document.getElementById("chart-rms"), { onZoom: zoom, onReset: reset, zero: true });
  const iso = (t) => new Date(t * 1000).toISOString();

  function query() {
    const q = new URLSearchParams({ points: String(points(score)) });
    if (view.span === "all" && first !== null) q.set("since", iso(first - 1));
    else if (view.span && view.span !== "all" && last !== null) q.set("since", iso(last - SPANS[view.span]));
    else if (!view.span) { q.set("since", iso(view.since)); q.set("until", iso(view.until)); }
    return q;
  }

  async function load() {
    const d = await getJSONOrSay(base + "/windows?" + query().toString());
    if (!d) return;
    first = d.first_unix; last = d.last_unix;
    for (const b of document.querySelectorAll("[data-span]")) b.classList.toggle("here", b.dataset.span === view.span);
    const span = { x0: d.since_unix, x1: d.until_unix, t: d.t, marks: d.faulty };
    score.setData({ ...span, series: [
      { label: "score", color: "#1f5fbf", min: d.score.min, max: d.score.max },
      { label: "threshold", color: "#1b1f24", dash: true, min: d.threshold.min, max: d.threshold.max },
    ] });
    rms.setData({ ...span, series: [
      { label: "residual rms %", color: "#7b3fb5", min: d.residual_rms_pct.min, max: d.residual_rms_pct.max },
    ] });
    label.textContent = d.since.slice(0, 19).replace("T", " ") + " \u2013 " + d.until.slice(0, 19).replace("T", " ") +
      " UTC \u00b7 " + d.windows + " windows" + (d.decimated ? " shown as " + d.points + " columns (min/max)" : "");
    if (!document.body.dataset.ready) {
      document.body.dataset.ready = "1";
      performance.mark("vw-first-chart");
    }
  }

  async function getJSONOrSay(url) {
    try { return await VW.getJSON(url); } catch (e) { label.textContent = e.message; return null; }
  }

  for (const b of document.querySelectorAll("[data-span]")) {
    b.addEventListener("click", () => { view.span = b.dataset.span; load(); });
  }
  load();
})();
