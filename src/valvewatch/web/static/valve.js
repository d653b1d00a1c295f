"use strict";
// One valve's alarm (where the data have alarms): its state, priority, newest faulty
// window and history, refreshed every poll-ms, and the acknowledge / shelve / unshelve
// buttons (shown to those who may act). The trends are trend.js's.
(() => {
  const { el, getJSON, action, poll, SYMBOLS, JOURNAL, body } = VW;
  if (body.dataset.alarms !== "1") return;
  const valve = body.dataset.valve;
  const base = "/api/valves/" + encodeURIComponent(valve);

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
