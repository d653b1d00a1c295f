"use strict";
// One valve's page: trends of window score (against its threshold) and residual rms over
// a chosen span, and the measured and predicted position and their residual over the same
// span (zoom synced), each decimated on the server to the chart's width; drag to zoom;
// the alarm's state, priority, diagnosis, history and actions, refreshed every poll-ms.
(() => {
  const { el, getJSON, action, poll, points, SYMBOLS, SPANS, JOURNAL } = VW;
  const valve = document.body.dataset.valve;
  const base = "/api/valves/" + encodeURIComponent(valve);
  const view = { span: "auto", since: null, until: null };
  let last = null;
  let first = null;
  const label = document.getElementById("span-label");

  const zoom = (t0, t1) => { view.span = null; view.since = t0; view.until = t1; load(); };
  const reset = () => { if (!view.span) view.span = "auto"; load(); };
  const score = new VWChart(document.getElementById("chart-score"), { onZoom: zoom, onReset: reset });
  const rms = new VWChart(document.getElementById("chart-rms"), { onZoom: zoom, onReset: reset, zero: true });
  const position = new VWChart(document.getElementById("chart-position"), { onZoom: zoom, onReset: reset });
  const residual = new VWChart(document.getElementById("chart-residual"), { onZoom: zoom, onReset: reset });
  const traceNote = document.getElementById("trace-note");

  const iso = (t) => new Date(t * 1000).toISOString();

  function query() {
    const q = new URLSearchParams({ points: String(points(score)) });
    if (view.span === "auto") return q;  // the server's default: the last day, or all if less
    if (view.span === "all" && first !== null) q.set("since", iso(first - 1));
    else if (view.span && last !== null) q.set("since", iso(last - SPANS[view.span]));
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
    if (view.span && view.span !== "auto" && hadLast === null && last !== null) return load();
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
    await loadTrace(d.since_unix, d.until_unix, mine);
    if (!document.body.dataset.ready) {
      document.body.dataset.ready = "1";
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

  async function refreshState() {
    const v = await getJSON(base);
    const badge = document.getElementById("valve-status");
    badge.className = "badge st-" + v.status;
    badge.replaceChildren(el("span", { class: "sym", text: SYMBOLS[v.status] }), v.status_label);
    document.getElementById("alarm-state").textContent = v.alarm.state;
    document.getElementById("alarm-priority").textContent = v.priority;
    document.querySelector(".reasons").textContent = v.reasons.join("; ");
    const f = v.last_fault;
    document.getElementById("last-fault").textContent = !f ? "No faulty window in the store."
      : "Latest faulty window (ending " + f.end_time.slice(0, 19).replace("T", " ") + " UTC): " +
        (f.diagnosis || "not diagnosed (a window judged before diagnosis existed)");
    const rows = v.journal.map((j) => el("tr", {}, ...JOURNAL
      .map((k) => el("td", { text: j[k] === null || j[k] === undefined ? "" : String(j[k]) }))));
    if (!rows.length) rows.push(el("tr", {}, el("td", { colspan: JOURNAL.length, text: "no alarm history" })));
    document.querySelector("table.journal tbody").replaceChildren(...rows);
  }

  for (const b of document.querySelectorAll("[data-span]")) {
    b.addEventListener("click", () => { view.span = b.dataset.span; load().catch((e) => { label.textContent = e.message; }); });
  }
  const result = document.querySelector(".action-result");
  for (const b of document.querySelectorAll("[data-action]")) {
    b.addEventListener("click", async () => {
      const act = b.dataset.action;
      const extra = act === "shelve" ? { for: document.getElementById("shelve-for").value } : {};
      try {
        const r = await action(valve, act, extra);
        result.textContent = r.changed ? r.transitions.map((t) => t.from + " \u2192 " + t.to).join(", ")
          : "alarm is " + r.state + "; nothing to " + act;
        await refreshState();
      } catch (e) { result.textContent = e.message; }
    });
  }
  let firstTick = true;
  poll(async () => {
    if (view.span || firstTick) await load();
    if (!firstTick) await refreshState();
    firstTick = false;
  });
})();
