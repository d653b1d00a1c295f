"use strict";
// A loop's page (fleet loop-check results): the trend of its OP, and of its PV and SP,
// over the stored record, with the stretch the methods judged shaded; and the OP-PV plot
// of that stretch (the PV, or a level's rate of change, against the OP), drawn from the
// cells its path crosses. Both come from /api/loops/NAME/trace. Drag across a trend to
// zoom both trends (the stored samples, fetched once at full detail), double-click to go
// back. A record without date-times is labelled in time from its first sample.
(() => {
  const { getJSON, points, plural, body } = VW;
  const base = "/api/loops/" + encodeURIComponent(body.dataset.loop) + "/trace";
  const note = document.getElementById("trace-note");
  const MAX_POINTS = JSON.parse(body.dataset.constants).max_points;
  let full = null;  // the stored samples undecimated, once a zoom asked for them
  let shown = null;
  const view = { x0: null, x1: null };

  const zoom = async (t0, t1) => {
    if (shown.decimated && !full) full = await getJSON(base + "?points=" + MAX_POINTS);
    view.x0 = t0; view.x1 = t1; draw(full || shown);
  };
  const reset = () => { view.x0 = view.x1 = null; draw(shown); };
  const opts = { onZoom: (a, b) => zoom(a, b).catch(say), onReset: reset };
  const op = new VWChart(document.getElementById("chart-op"), opts);
  const pv = new VWChart(document.getElementById("chart-pv"), opts);
  const opPv = new VWScatter(document.getElementById("chart-op-pv"));

  const series = (d, key, label, color, dash) =>
    ({ label, color, dash, min: d[key].min, max: d[key].max, mean: d[key].mean });

  function draw(d) {
    const span = { x0: view.x0 ?? d.since_unix, x1: view.x1 ?? d.until_unix, t: d.t,
      band: d.judged, message: d.note || "no samples" };
    const unit = d.pv_unit ? " (" + d.pv_unit + ")" : "";
    op.setData({ ...span, series: [series(d, "op", "OP", "#1f77b4")] });
    const hasSp = d.sp.max.some((x) => x !== null);
    pv.setData({ ...span, series: [series(d, "pv", "PV" + unit, "#d62728"),
      ...(hasSp ? [series(d, "sp", "SP", "#2ca02c", true)] : [])] });
  }

  function drawOpPv(d) {
    const c = d.op_pv;
    const y = c && c.y_signal === "pv_rate" ? "rate of change of the PV, per s" : "PV";
    opPv.setData(c && c.samples ? { ...c, xLabel: "OP", yLabel: y }
      : { x: [], y: [], n: [], message: d.note || "no samples judged" });
  }

  const say = (e) => { note.textContent = e.message; };

  async function load() {
    shown = await getJSON(base + "?points=" + points(op));
    if (!shown.unix) {  // seconds from the record's start: label them as a clock from 00:00
      body.dataset.tz = "UTC";
      op.opts.timeTitle = pv.opts.timeTitle = "time from the record's start";
    }
    draw(shown);
    drawOpPv(shown);
    if (shown.note) note.textContent = shown.note;
    else if (shown.decimated) note.textContent += " " + plural(shown.samples, "stored sample") +
      " shown as " + shown.points + " columns (shaded: least to greatest; line: mean).";
    body.dataset.ready = "1";
  }
  load().catch(say);
})();
