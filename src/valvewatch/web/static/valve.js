"use strict";
// One valve's alarm (where the data have alarms): its state, priority, newest faulty
// window, signals and history, refreshed every poll-ms, and the actions that the alarm's
// state allows (Acknowledge only while unacknowledged, Unshelve only while shelved),
// shown to those who may act. The trends are trend.js's.
(() => {
  const { el, getJSON, action, poll, when, scoreWords, SYMBOLS, JOURNAL, ACKABLE, body } = VW;
  if (body.dataset.alarms !== "1") return;
  const valve = body.dataset.valve;
  const base = "/api/valves/" + encodeURIComponent(valve);
  const unix = (iso) => (iso ? Date.parse(iso) / 1000 : null);

  function badge(status, label) {
    return el("span", { class: "badge st-" + status },
      el("span", { class: "sym", text: SYMBOLS[status] }), label);
  }

  // Show only the buttons the alarm's state allows.
  function offer(state) {
    const show = (sel, on) => { const b = document.querySelector(sel); if (b) b.hidden = !on; };
    show("[data-action='ack']", ACKABLE.includes(state));
    show("[data-action='unshelve']", state === "shelved");
    show("[data-action='unsuppress']", state === "suppressed");
    show(".actions .shelve", state !== "shelved" && state !== "suppressed");
  }

  function journalRows(v) {
    const rows = v.journal.map((j) => el("tr", {}, ...JOURNAL.map((k) => el("td", {
      text: k === "time" ? when(unix(j.time)) : j[k] === null || j[k] === undefined ? "" : String(j[k]),
    }))));
    if (!rows.length) rows.push(el("tr", {}, el("td", { colspan: JOURNAL.length, text: "no alarm history" })));
    document.querySelector("table.journal tbody").replaceChildren(...rows);
  }

  async function refreshState() {
    const v = await getJSON(base);
    const status = document.getElementById("valve-status");
    status.className = "badge st-" + v.status;
    status.replaceChildren(el("span", { class: "sym", text: SYMBOLS[v.status] }), v.status_label);
    document.getElementById("beneath").replaceChildren(...(v.beneath ? [badge(v.beneath.status, v.beneath.status_label), " ",
      el("small", { text: v.beneath.reasons.join("; ") + ", under the signal problem" })] : []));
    const signal = document.getElementById("signal");
    signal.hidden = !v.signal;
    signal.textContent = v.signal ? v.signal[0].toUpperCase() + v.signal.slice(1) + " since " +
      when(v.last_sample_unix) + ": the detector cannot judge the valve until they return." : "";
    document.getElementById("alarm-state").textContent = v.alarm.state;
    document.getElementById("alarm-priority").textContent = v.priority;
    document.querySelector(".reasons").textContent = v.reasons.join("; ");
    const w = v.last_window;
    document.getElementById("score-words").replaceChildren(...(w ? ["Last window (ending " + when(w.end_unix) + "): ",
      el("strong", { text: scoreWords(w) }), " \u00b7 verdict ", el("strong", { text: w.verdict })] : ["No window judged yet."]));
    const f = v.last_fault;
    document.getElementById("last-fault").replaceChildren(
      f ? "Latest faulty window (ending " + when(unix(f.end_time)) + "): " : "",
      el("span", { id: "last-fault-text", text: !f ? "No faulty window in the store."
        : f.diagnosis || "not diagnosed (a window judged before diagnosis existed)" }));
    journalRows(v);
    offer(v.alarm.state);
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
  let firstTick = true;  // the page was rendered with the state just now
  poll(async () => { if (!firstTick) await refreshState(); firstTick = false; });
})();
