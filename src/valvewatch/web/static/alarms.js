"use strict";
// The alarm list (ISA-18.2 states), worst first, with acknowledge / shelve / unshelve.
(() => {
  const { el, badge, getJSON, action, live, message, plural, when, initial, ACKABLE, SEVERITY } = VW;
  if (document.body.dataset.alarms !== "1") return;  // data without alarms: a note only
  const rows = document.getElementById("alarm-rows");
  const showNormal = document.getElementById("show-normal");
  const counts = document.getElementById("counts");
  const readOnly = document.body.dataset.readOnly === "1";

  async function act(valve, what) {
    const extra = what === "shelve" ? { for: document.getElementById("shelve-for").value } : {};
    try {
      const r = await action(valve, what, extra);
      message(valve + ": " + (r.changed ? r.transitions.map((t) => t.from + " \u2192 " + t.to).join(", ")
        : "alarm is " + r.state + "; nothing to " + what));
      await load();
    } catch (e) { message(valve + ": " + e.message, true); }
  }

  function buttons(a) {
    if (readOnly) return "";
    const b = (what, text) => el("button", { type: "button", "data-action": what, "data-valve": a.valve,
      onclick: () => act(a.valve, what) }, text);
    if (a.state === "shelved") return el("span", {}, b("unshelve", "Unshelve"));
    if (a.state === "suppressed") return el("span", {}, b("unsuppress", "Return to service"));
    return el("span", {}, ACKABLE.includes(a.state) ? b("ack", "Acknowledge") : null, b("shelve", "Shelve"));
  }

  const unix = (iso) => (iso ? Date.parse(iso) / 1000 : null);

  async function load() {
    draw(await getJSON("/api/alarms" + (showNormal.checked ? "?all=1" : "")));
  }

  function draw(d) {
    // ISA-18.2: the highest priority first, then the worst NE 107 status, then the name
    d.alarms.sort((x, y) => x.priority_rank - y.priority_rank || SEVERITY[x.status] - SEVERITY[y.status] ||
      x.valve.localeCompare(y.valve));
    rows.replaceChildren(...d.alarms.map((a) => el("tr", { "data-valve": a.valve, "data-state": a.state },
      // each cell says its column (data-label): a narrow window shows a row as a card
      el("td", { class: "state", "data-label": "state", text: a.state +
        (a.shelved_until ? " until " + when(unix(a.shelved_until)) : "") + (a.chattering ? " (chattering)" : "") }),
      el("td", { class: "time", "data-label": "since", text: when(unix(a.raised_at || a.last_change)) }),
      el("td", { "data-label": "valve" }, el("a", { href: "/valves/" + encodeURIComponent(a.valve), text: a.valve })),
      el("td", { class: "priority pr-" + a.priority, "data-label": "priority", text: a.priority }),
      el("td", { "data-label": "NE 107" }, badge(a.status, a.status_label)),
      el("td", { "data-label": "cause" }, el("div", { class: "cause", text: a.cause || "" }),
        a.action ? el("div", { class: "action", text: "action: " + a.action }) : null,
        a.onset ? el("div", { class: "onset", text: "onset: " + when(unix(a.onset)) }) : null,
        a.detail && a.detail !== a.cause ? el("div", { class: "detail", text: a.detail }) : null,
        a.diagnosis ? el("div", { class: "diagnosis", text: "diagnosis: " + a.diagnosis }) : null),
      el("td", {}, buttons(a)))));
    if (!d.alarms.length) rows.append(el("tr", {}, el("td", { colspan: 7, text: "no alarms" })));
    counts.textContent = plural(d.alarms.length, "alarm");
    document.body.dataset.ready = "1";
  }

  showNormal.addEventListener("change", () => load().catch((e) => message(e.message, true)));
  const first = initial("alarm-rows");
  if (first) draw(first);  // the list the page was rendered with, before any request
  live(load);  // redrawn when the store changes (server-sent events), else polled
})();
