"use strict";
// A valve's trends, the one script of every valve page: the window score (against its
// threshold) and the residual rms over a chosen span, each decimated on the server to
// the chart's width; drag to zoom, double-click to go back. Where the data keep samples
// (data-trace="1"), the measured and predicted position and their residual follow the
// same span. Live data (data-grows="1") open on the last day and are fetched again every
// poll-ms while a span (not a zoom) is shown; a batch result opens on its whole record
// and is fetched once.
const VWTrend = (() => {
  const { getJSON, poll, points, SPANS, body } = VW;
  const valve = body.dataset.valve;
  const base = "/api/valves/" + encodeURIComponent(valve);
  const live = body.dataset.grows === "1";
  const view = { span: live ? "auto" : "all", since: null, until: null };
  let first = null;
  let last = null;
  const label = document.getElementById("span-label");

  const zoom = (t0, t1) => { view.span = null; view.since = t0; view.until = t1; load(); };
  const reset = () => { if (!view.span) view.span = live ? "auto" : "all"; load(); };
  const chart = (id, extra) => new VWChart(document.getElementById(id), { onZoom: zoom, onReset: reset, ...extra });
  const score = chart("chart-score");
  const rms = chart("chart-rms", { zero: true });
  const traced = body.dataset.trace === "1" && document.getElementById("chart-position");
  const position = traced ? chart("chart-position") : null;
  const residual = traced ? chart("chart-residual") : null;
  const traceNote = document.getElementById("trace-note");
  const iso = (t) => new Date(t * 1000).toISOString();
  const when = (s) => s.slice(0, 19).replace("T", " ");

  function query() {
    const q = new URLSearchParams({ points: String(points(score)) });
    if (view.span === "auto") return q;  // the server's default: the last day, or all if less
    if (view.span === "all" && first !== null) q.set("since", iso(first - 1));
    else if (view.span && view.span !== "all" && last !== null) q.set("since", iso(last - SPANS[view.span]));
    else if (!view.span) { q.set("since", iso(view.since)); q.set("until", iso(view.until)); }
    return q;
  }

  // a load started later (a zoom during a poll's load) wins: an older answer is dropped
  let loads = 0;

  async function load() {
    const mine = ++loads;
    const d = await getJSON(base + "/windows?" + query().toString());
    if (mine !== loads) return;
    const hadLast = last;
    first = d.first_unix; last = d.last_unix;
    // a span relative to the last window asked before the last window was known
    if (view.span && !["auto", "all"].includes(view.span) && hadLast === null && last !== null) return load();
    for (const b of document.querySelectorAll("[data-span]")) b.classList.toggle("here", b.dataset.span === view.span);
    const span = { x0: d.since_unix, x1: d.until_unix, t: d.t, marks: d.faulty };
    score.setData({ ...span, series: [
      { label: "score", color: "#1f5fbf", min: d.score.min, max: d.score.max },
      { label: "threshold", color: "#1b1f24", dash: true, min: d.threshold.min, max: d.threshold.max },
    ] });
    rms.setData({ ...span, series: [
      { label: "residual rms %", color: "#7b3fb5", min: d.residual_rms_pct.min, max: d.residual_rms_pct.max },
    ] });
    label.textContent = when(d.since) + " \u2013 " + when(d.until) + " UTC \u00b7 " + d.windows + " windows" +
      (d.decimated ? " shown as " + d.points + " columns (min/max)" : "");
    if (traced) await loadTrace(d.since_unix, d.until_unix, mine);
    if (!body.dataset.ready) {
      body.dataset.ready = "1";
      performance.mark("vw-first-chart");
    }
  }

  // The samples over the score chart's span (so a zoom shows both at once).
  async function loadTrace(since, until, mine) {
    const q = new URLSearchParams({ since: iso(since), until: iso(until), points: String(points(position)) });
    const d = await getJSON(base + "/trace?" + q.toString());
    if (mine !== loads) return;
    const span = { x0: d.since_unix, x1: d.until_unix, t: d.t, message: d.note || "no samples in this span" };
    position.setData({ ...span, series: [
      { label: "measured", color: "#1b1f24", min: d.position.min, max: d.position.max },
      { label: "predicted", color: "#e07b00", dash: true, min: d.predicted.min, max: d.predicted.max },
    ] });
    residual.setData({ ...span, series: [
      { label: "residual", color: "#7b3fb5", min: d.residual.min, max: d.residual.max },
    ] });
    traceNote.textContent = d.note ? d.note : d.samples + " samples" +
      (d.decimated ? " shown as " + d.points + " columns (min/max)" : "");
    document.getElementById("chart-position").dataset.samples = String(d.samples);
  }

  const say = (e) => { label.textContent = e.message; };
  for (const b of document.querySelectorAll("[data-span]")) {
    b.addEventListener("click", () => { view.span = b.dataset.span; load().catch(say); });
  }
  if (live) {
    let firstTick = true;
    poll(async () => { if (view.span || firstTick) await load(); firstTick = false; });
  } else {
    load().catch(say);
  }
  return { load };
})();
