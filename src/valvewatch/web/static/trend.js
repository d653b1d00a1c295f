"use strict";
// A valve's trends, the one script of every valve page: the residual rms against its
// limit and the window score against its threshold over a chosen span, each decimated on
// the server to the chart's width; drag to zoom, double-click to go back. Where the data
// keep samples (data-trace="1"), the measured and predicted position and their residual
// follow the same span (envelope and mean), with the signature (input against position)
// and the position histogram of the span. The health figures (travel, reversals, time at
// the stops, the residual's trend) are of the same span. Live data (data-grows="1") open
// on the last day and are fetched again every poll-ms while a span (not a zoom) is shown;
// a batch result opens on its whole record and is fetched once.
const VWTrend = (() => {
  const { el, getJSON, poll, points, plural, when, SPANS, body } = VW;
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
  const signature = traced ? new VWScatter(document.getElementById("chart-signature")) : null;
  const histogram = traced ? new VWBars(document.getElementById("chart-histogram")) : null;
  const healthTable = document.getElementById("health");
  const iso = (t) => new Date(t * 1000).toISOString();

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
    const limit = d.residual_limit_pct;
    rms.setData({ ...span, series: [
      { label: "residual rms, % of stroke", color: "#7b3fb5", min: d.residual_rms_pct.min, max: d.residual_rms_pct.max },
      ...(limit && limit.max.some((x) => x !== null) ? [
        { label: "limit (the threshold on this scale)", color: "#d0021b", dash: true, min: limit.min, max: limit.max }] : []),
    ] });
    label.textContent = when(d.since_unix) + " \u2013 " + when(d.until_unix) + " \u00b7 " + plural(d.windows, "window") +
      (d.decimated ? " shown as " + d.points + " columns (least, greatest)" : "");
    if (traced) await loadTrace(d.since_unix, d.until_unix, mine);
    await loadHealth(d.since_unix, d.until_unix, mine);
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
      { label: "measured", color: "#1b1f24", min: d.position.min, max: d.position.max, mean: d.position.mean },
      { label: "predicted", color: "#e07b00", dash: true, min: d.predicted.min, max: d.predicted.max, mean: d.predicted.mean },
    ] });
    residual.setData({ ...span, series: [
      { label: "residual", color: "#7b3fb5", min: d.residual.min, max: d.residual.max, mean: d.residual.mean },
    ] });
    traceNote.textContent = d.note ? d.note : plural(d.samples, "sample") +
      (d.decimated ? " shown as " + d.points + " columns (shaded: least to greatest; line: mean)" : "");
    document.getElementById("chart-position").dataset.samples = String(d.samples);
  }

  function duration(s) {
    if (s < 90) return Math.round(s) + " s";
    if (s < 5400) return Math.round(s / 60) + " min";
    if (s < 172800) return (s / 3600).toFixed(1) + " h";
    return (s / 86400).toFixed(1) + " d";
  }

  // The health figures of the span: a table, the signature and the histogram.
  async function loadHealth(since, until, mine) {
    const q = new URLSearchParams({ since: iso(since), until: iso(until) });
    const d = await getJSON(base + "/health?" + q.toString());
    if (mine !== loads) return;
    const h = d.health, p = d.projection;
    const rows = [];
    const row = (k, v, id) => rows.push(el("tr", id ? { "data-fact": id } : {}, el("th", { text: k }), el("td", { text: v })));
    if (h) {
      const pct = (x) => (x >= 10 ? Math.round(x) : x.toPrecision(2));
      row("samples", plural(h.samples, "sample") + " over " + duration(h.seconds), "samples");
      row("travel accumulated", pct(h.travel_pct) + " % of stroke (" + h.strokes.toPrecision(3) + " full strokes)", "travel");
      row("reversals", plural(h.reversals, "reversal") + " (" + h.cycles + " cycles)", "reversals");
      row("time at the stops", "at 0 %: " + duration(h.time_at_low_s) + " \u00b7 at 100 %: " + duration(h.time_at_high_s), "stops");
      row("counted through", "a deadband of " + h.deadband_pct + " % of stroke; a stop is within " + h.stop_band_pct +
        " % of it; stroke " + h.position_range[0] + " to " + h.position_range[1] + (d.position_range_known ? "" : " (assumed)"));
    } else {
      row("samples", d.note || "none in this span");
    }
    row("residual trend", p.words, "projection");
    healthTable.replaceChildren(el("tbody", {}, ...rows));
    healthTable.dataset.ready = "1";
    if (!traced) return;
    const sig = d.signature;
    signature.setData(sig && sig.samples ? { ...sig, xLabel: "input (its units)", yLabel: "position (its units)" }
      : { x: [], y: [], n: [], message: d.note || "no samples in this span" });
    histogram.setData(h ? { edges: h.histogram_edges_pct, values: h.histogram_s.map((s) => s / 60),
      xLabel: "position, % of stroke", yLabel: "minutes" } : { edges: [], values: [], message: d.note });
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
