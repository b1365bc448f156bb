"""A trace as one self-contained HTML page: the tree, coloured tick by tick.

The page has everything inline (CSS, JavaScript, the trace as JSON; a Content Security
Policy forbids any other source), so it opens from a file, a CI artifact or an e-mail
without network. It draws the tree as an indented outline of boxes, each coloured by
the node's stored status at the selected tick, with the tick's leaf events on the
leaves; a slider, previous/next buttons and the arrow keys move over the ticks; beside
the tree the property's state at that tick, the world and blackboard values (the
changed ones highlighted) and the node under the pointer with its XML line. The URL's
``#tick=K`` (or ``?tick=K``) selects the tick it opens at.

The trace only records the stored statuses that changed in a tick;
:func:`statuses_per_tick` rebuilds every node's status at every tick from them.
"""

from __future__ import annotations

import html
import json
import re
from pathlib import Path
from typing import Any, Iterable, Sequence

from carve.model.ir import Node, Tree
from carve.runtime.machine import TickMode
from carve.runtime.state import Value
from carve.runtime.trace import Trace, TraceStep
from carve.textfile import MAX_TEXT_BYTES, clip

#: The fill of a node's box per status; FAILURE's red is also the violation's.
STATUS_COLOURS = {
    "IDLE": "#d4d4d8",
    "RUNNING": "#2563eb",
    "SUCCESS": "#16a34a",
    "FAILURE": "#dc2626",
    "SKIPPED": "#f1f5f9",
}
VIOLATION_COLOUR = STATUS_COLOURS["FAILURE"]
#: One letter per status in the page's data: a tick's statuses are one short string.
STATUS_CODES = {"IDLE": "I", "RUNNING": "R", "SUCCESS": "S", "FAILURE": "F", "SKIPPED": "K"}
#: A source line longer than this is cut in the node panel.
SHOWN_SOURCE = 240


def statuses_per_tick(trace: Trace, uids: Iterable[int]) -> list[dict[int, str]]:
    """Every node's stored status after each step of ``trace`` (IDLE until the trace
    reports one): a node's status at tick k is the last one reported at or before k."""
    current = {uid: "IDLE" for uid in uids}
    out = []
    for step in trace.steps:
        current.update(step.statuses)
        out.append(dict(current))
    return out


def page_kind(trace: Trace) -> str:
    """What the trace shows: a counterexample, a witness (a reached property) or a run."""
    if trace.property is None:
        return "run"
    return "witness" if trace.verdict in ("proved", "reachable") else "counterexample"


def focus_tick(trace: Trace) -> int | None:
    """The tick the page points at: the first at which the trace's property is violated,
    else a counterexample's or witness's last tick (a lasso's, a reached state); None
    for a run's trace."""
    if trace.property is None or not trace.steps:
        return None
    for step in trace.steps:
        record = step.monitor(trace.property)
        if record is not None and record.state == "violated":
            return step.tick
    return trace.steps[-1].tick


def render_html(trace: Trace, tree: Tree, *, description: str = "", summary: str = "") -> str:
    """The page for ``trace`` of ``tree``. ``description`` is the property's, ``summary``
    the verdict line the report printed (both optional)."""
    data = page_data(trace, tree, description=description, summary=summary)
    title = f"carve: {data['kind']} for {trace.property}" if trace.property else f"carve: run of {trace.tree}"
    substitutions = {"TITLE": html.escape(title), "DATA": _script_json(data)}
    substitutions.update({f"COLOUR_{status}": colour for status, colour in STATUS_COLOURS.items()})
    return re.sub(r"__CARVE_([A-Z]+(?:_[A-Z]+)*)__", lambda m: substitutions[m.group(1)], _TEMPLATE)


def page_data(trace: Trace, tree: Tree, *, description: str = "", summary: str = "") -> dict[str, Any]:
    """Everything the page's script shows, as JSON-ready values (all values as text)."""
    nodes = list(tree.root.walk())
    parents = {child.uid: node.uid for node in nodes for child in node.children}
    sources = _source_lines(tree.files)
    statuses = statuses_per_tick(trace, (node.uid for node in nodes))
    ticks = []
    previous: TraceStep | None = None
    for step, status in zip(trace.steps, statuses):
        ticks.append({
            "tick": step.tick,
            "root": step.root,
            "passes": [[str(event) for event in events] for events in step.passes],
            "events": {str(event.uid): event.outcome for event in step.events},  # the last event of each leaf
            "status": "".join(STATUS_CODES.get(status[node.uid], "I") for node in nodes),
            "world": _values(previous.world if previous else None, step.world),
            "blackboard": _values(previous.blackboard if previous else None, step.blackboard),
            "monitors": [{"property": m.property, "state": m.state, "since": m.tick, "node": m.node,
                          "line": m.line, "detail": m.detail} for m in step.monitors],
            "flagged": _flagged(step, trace.property, nodes),
            "never_returns": step.never_returns,
        })
        previous = step
    return {
        "kind": page_kind(trace),
        "tree": trace.tree,
        "main_tree": trace.main_tree,
        "mode": TickMode(trace.mode).label,
        "period_ms": trace.period_ms,
        "properties": trace.properties,
        "property": trace.property,
        "description": description,
        "summary": summary,
        "verdict": trace.verdict,
        "loop_start": trace.loop_start,
        "focus": focus_tick(trace),
        "nodes": [_node_record(node, parents.get(node.uid, 0), sources) for node in nodes],
        "ticks": ticks,
    }


def _node_record(node: Node, parent: int, sources: dict[str, list[str]]) -> dict[str, Any]:
    lines = sources.get(node.location.file, [])
    line = node.location.line
    source = clip(lines[line - 1].strip(), SHOWN_SOURCE) if 1 <= line <= len(lines) else ""
    return {"uid": node.uid, "parent": parent, "id": node.id, "name": node.name, "path": node.path,
            "category": node.category.value, "line": str(node.location), "source": source}


def _source_lines(files: Sequence[str]) -> dict[str, list[str]]:
    """Each tree file's lines, for the node panel; a file that cannot be read shows none."""
    out = {}
    for file in files:
        try:
            path = Path(file)
            if path.stat().st_size > MAX_TEXT_BYTES:
                continue
            out[file] = path.read_text(encoding="utf-8", errors="replace").splitlines()
        except OSError:
            continue
    return out


def _show(value: Value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return value if isinstance(value, str) else repr(value)


def _values(before: Sequence[tuple[str, Value]] | None,
            after: Sequence[tuple[str, Value]]) -> list[list[str | None]]:
    """``[name, value, was]`` rows; ``was`` is None when the value did not change (or at
    the initial state), ``(unset)`` for a new entry, and a removed entry reads ``(unset)``."""
    if before is None:
        return [[name, _show(value), None] for name, value in after]
    old = dict(before)
    rows: list[list[str | None]] = []
    for name, value in after:
        if name not in old:
            rows.append([name, _show(value), "(unset)"])
        elif old[name] != value or type(old[name]) is not type(value):
            rows.append([name, _show(value), _show(old[name])])
        else:
            rows.append([name, _show(value), None])
    names = {name for name, _ in after}
    rows += [[name, "(unset)", _show(value)] for name, value in before if name not in names]
    return rows


def _flagged(step: TraceStep, prop: str | None, nodes: Sequence[Node]) -> list[int]:
    """The nodes the property's violation at this step concerns: by name (a monitor
    names them ``a, b``) or by the XML line it gives."""
    record = step.monitor(prop) if prop is not None else None
    if record is None or record.state != "violated":
        return []
    names = set((record.node or "").split(", ")) - {""}
    return [node.uid for node in nodes if node.name in names or str(node.location) == record.line]


def _script_json(data: dict[str, Any]) -> str:
    """JSON that can sit inside ``<script>``: no ``<`` (so no ``</script>`` nor
    ``<!--``), ``>`` or ``&``, and no line separators JavaScript once refused."""
    text = json.dumps(data, ensure_ascii=False, separators=(",", ":"))
    for char, escape in (("<", "\\u003c"), (">", "\\u003e"), ("&", "\\u0026"),
                         ("\u2028", "\\u2028"), ("\u2029", "\\u2029")):
        text = text.replace(char, escape)
    return text


_TEMPLATE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<meta name="viewport" content="width=device-width, initial-scale=1">
<meta http-equiv="Content-Security-Policy"
      content="default-src 'none'; style-src 'unsafe-inline'; script-src 'unsafe-inline'; img-src data:">
<title>__CARVE_TITLE__</title>
<style>
:root {
  --idle: __CARVE_COLOUR_IDLE__; --running: __CARVE_COLOUR_RUNNING__; --success: __CARVE_COLOUR_SUCCESS__;
  --failure: __CARVE_COLOUR_FAILURE__; --skipped: __CARVE_COLOUR_SKIPPED__;
  --edge: #9aa3ad; --ink: #1f2937; --muted: #6b7280; --panel: #f8fafc; --changed: #fde68a; --mark: #7f1d1d;
}
* { box-sizing: border-box; }
body { margin: 0; font: 14px/1.35 system-ui, -apple-system, "Segoe UI", sans-serif; color: var(--ink); background: #fff; }
header { padding: 10px 16px 6px; border-bottom: 1px solid #e5e7eb; }
h1 { font-size: 17px; margin: 0 0 2px; }
.meta, .muted { color: var(--muted); font-size: 12.5px; }
.bar { display: flex; align-items: center; gap: 8px; padding: 8px 16px; border-bottom: 1px solid #e5e7eb; flex-wrap: wrap; }
.bar button { font: inherit; padding: 2px 10px; border: 1px solid #cbd5e1; border-radius: 4px; background: #fff; cursor: pointer; }
.bar button:disabled { opacity: .4; cursor: default; }
#slider { flex: 1; min-width: 200px; accent-color: #374151; }
#ticklabel { font-weight: 600; min-width: 90px; }
#strip { display: flex; flex-wrap: wrap; gap: 2px; padding: 4px 16px 8px; border-bottom: 1px solid #e5e7eb; }
#strip span { min-width: 24px; padding: 0 3px; text-align: center; font-size: 11.5px; border: 1px solid #d1d5db;
  border-radius: 3px; cursor: pointer; user-select: none; }
#strip span.loop { border-bottom: 3px double var(--muted); }
#strip span.focus { border: 2px solid var(--mark); color: var(--mark); font-weight: 700; }
#strip span.selected { background: var(--ink); color: #fff; }
main { display: flex; align-items: flex-start; gap: 16px; padding: 10px 16px; }
#treebox { flex: 1; min-width: 0; overflow: auto; }
aside { width: 400px; flex: none; }
section { background: var(--panel); border: 1px solid #e5e7eb; border-radius: 6px; padding: 8px 10px; margin-bottom: 10px; }
section h2 { font-size: 12.5px; text-transform: uppercase; letter-spacing: .04em; color: var(--muted); margin: 0 0 4px; }
#events { font-family: ui-monospace, Menlo, Consolas, monospace; font-size: 12.5px; word-break: break-word; }
#state { margin-top: 6px; padding: 5px 8px; border-radius: 4px; }
#state.violated { background: var(--failure); color: #fff; font-weight: 600; }
#state.satisfied { background: #dcfce7; }
#state.pending { background: #fef3c7; }
#where { margin-top: 4px; padding-left: 6px; border-left: 3px solid var(--mark); font-size: 12.5px; }
table { border-collapse: collapse; width: 100%; font-size: 12.5px; }
td { padding: 1px 4px; vertical-align: top; font-family: ui-monospace, Menlo, Consolas, monospace; word-break: break-all; }
td:first-child { color: var(--muted); width: 45%; }
tr.changed td { background: var(--changed); }
.was { color: var(--muted); }
ul.tree, ul.tree ul { list-style: none; margin: 0; padding: 0; }
ul.tree ul { padding-left: 30px; }
ul.tree li { position: relative; padding: 3px 0; }
ul.tree ul > li::before { content: ""; position: absolute; left: -18px; top: 0; bottom: 0; border-left: 2px solid var(--edge); }
ul.tree ul > li:last-child::before { bottom: auto; height: 18px; }
ul.tree ul > li::after { content: ""; position: absolute; left: -18px; top: 17px; width: 16px; border-top: 2px solid var(--edge); }
.node { display: inline-flex; align-items: center; gap: 6px; padding: 4px 8px; min-height: 28px; border-radius: 5px;
  border: 1px solid rgba(0,0,0,.25); cursor: pointer; white-space: nowrap; }
.node .nid { font-weight: 700; }
.node .tag { font-size: 10.5px; letter-spacing: .03em; opacity: .85; }
.node .ev { font: 700 11px ui-monospace, Menlo, Consolas, monospace; color: #fff; border: 1px solid #fff; border-radius: 3px; padding: 0 4px; }
/* the leaf's event this tick, coloured by its outcome (its stored status may be IDLE again: a finished tree resets) */
.node .ev[data-outcome="S"] { background: var(--success); }
.node .ev[data-outcome="F"] { background: var(--failure); }
.node .ev[data-outcome="R"] { background: var(--running); }
.node .ev[data-outcome="H"] { background: #4b5563; }
.node[data-status="IDLE"] { background: var(--idle); }
.node[data-status="RUNNING"] { background: var(--running); color: #fff; }
.node[data-status="SUCCESS"] { background: var(--success); color: #fff; }
.node[data-status="FAILURE"] { background: var(--failure); color: #fff; }
.node[data-status="SKIPPED"] { background: var(--skipped); border-style: dashed; color: var(--muted); }
.node.flagged { outline: 3px solid var(--failure); outline-offset: 2px; }
.node.pinned { box-shadow: 0 0 0 3px #111827; }
#nodeinfo pre { margin: 4px 0 0; padding: 4px 6px; background: #fff; border: 1px solid #e5e7eb; border-radius: 4px;
  white-space: pre-wrap; word-break: break-all; font-size: 12px; }
.note { color: var(--mark); font-size: 12.5px; margin-top: 4px; }
</style>
</head>
<body>
<header>
  <h1 id="title"></h1>
  <div id="description"></div>
  <div class="meta" id="meta"></div>
</header>
<div class="bar">
  <button id="prev" title="previous tick (left arrow)">&#9664; prev</button>
  <input id="slider" type="range" min="0" value="0" step="1" aria-label="tick">
  <button id="next" title="next tick (right arrow)">next &#9654;</button>
  <span id="ticklabel"></span>
  <button id="tofocus"></button>
</div>
<div id="strip"></div>
<main>
  <div id="treebox"><ul class="tree" id="tree"></ul></div>
  <aside>
    <section id="property"><h2>Property</h2><div id="propname"></div><div id="state"></div><div id="where"></div>
      <div id="others"></div></section>
    <section><h2>Tick</h2><div id="events"></div><div class="note" id="ticknote"></div></section>
    <section id="nodeinfo"><h2>Node</h2><div class="muted" id="nodehint">point at a node (click keeps it)</div>
      <div id="nodetext"></div><pre id="nodesource" hidden></pre></section>
    <section><h2>World</h2><table id="world"></table></section>
    <section><h2>Blackboard</h2><table id="blackboard"></table></section>
  </aside>
</main>
<script type="application/json" id="carve-data">__CARVE_DATA__</script>
<script>
"use strict";
(function () {
  const data = JSON.parse(document.getElementById("carve-data").textContent);
  const STATUS = {I: "IDLE", R: "RUNNING", S: "SUCCESS", F: "FAILURE", K: "SKIPPED"};
  const $ = (id) => document.getElementById(id);
  const el = (tag, cls, text) => {
    const e = document.createElement(tag);
    if (cls) e.className = cls;
    if (text !== undefined && text !== null) e.textContent = text;
    return e;
  };
  const ticks = data.ticks;
  const byUid = new Map(data.nodes.map((n, i) => [n.uid, i]));
  let index = 0;
  let pinned = null;

  // header
  $("title").textContent = data.property ? `${data.kind} for ${data.property}` : `run of ${data.tree}`;
  $("description").textContent = data.description || "";
  $("meta").textContent = [`tree ${data.main_tree} in ${data.tree}`, data.mode, `every ${data.period_ms} ms`,
    data.properties ? `properties ${data.properties}` : null, data.summary || null].filter(Boolean).join(" \\u00b7 ");
  if (data.focus === null) $("tofocus").hidden = true;
  else $("tofocus").textContent = (data.kind === "counterexample" ? "violation" : "reached") + ` (tick ${data.focus})`;

  // the tree: nodes come in pre-order, so a node's parent is always drawn before it
  const boxes = [];
  const lists = new Map();
  data.nodes.forEach((n) => {
    const li = el("li");
    const box = el("div", "node");
    box.dataset.uid = n.uid;
    box.dataset.name = n.name;
    box.tabIndex = 0;
    box.title = `${n.id} ${n.name} \\u2014 ${n.line}`;
    box.append(el("span", "nid", n.id));
    if (n.name !== n.id) box.append(el("span", "nname", n.name));
    box.append(el("span", "tag"), el("span", "ev"));
    box.addEventListener("mouseenter", () => showNode(n.uid));
    box.addEventListener("mouseleave", () => showNode(pinned));
    box.addEventListener("click", () => { pinned = pinned === n.uid ? null : n.uid; showNode(pinned); paint(); });
    li.append(box);
    boxes.push(box);
    let parentList = $("tree");
    if (n.parent) {
      parentList = lists.get(n.parent);
      if (!parentList) {
        parentList = el("ul");
        boxes[byUid.get(n.parent)].parentNode.append(parentList);
        lists.set(n.parent, parentList);
      }
    }
    parentList.append(li);
  });

  // the strip of ticks
  const cells = ticks.map((t, i) => {
    const c = el("span", null, t.tick === data.focus ? `${t.tick}!` : String(t.tick));
    if (t.tick === data.focus) c.classList.add("focus");
    if (data.loop_start !== null && t.tick > data.loop_start) c.classList.add("loop");
    c.addEventListener("click", () => select(i));
    $("strip").append(c);
    return c;
  });
  if (ticks.length > 400) $("strip").hidden = true;  // the slider is enough for a long run
  $("slider").max = String(Math.max(ticks.length - 1, 0));

  function status(i, uid) {
    const pos = byUid.get(uid);
    return pos === undefined ? "IDLE" : STATUS[ticks[i].status[pos]] || "IDLE";
  }

  function showNode(uid) {
    const n = uid === null ? null : data.nodes[byUid.get(uid)];
    $("nodehint").hidden = n !== null;
    $("nodetext").textContent = n ? `#${n.uid} ${n.id} "${n.name}" (${n.category}), ${n.path}, at ${n.line}: ` +
      status(index, n.uid) + (ticks[index].events[n.uid] ? `, ${n.name}:${ticks[index].events[n.uid]} this tick` : "") : "";
    $("nodesource").hidden = !(n && n.source);
    $("nodesource").textContent = n ? n.source : "";
  }

  function table(target, rows) {
    target.replaceChildren();
    if (!rows.length) { target.append(el("tr")); target.lastChild.append(el("td", "muted", "(none)")); return; }
    rows.forEach(([name, value, was]) => {
      const tr = el("tr", was === null ? null : "changed");
      const cell = el("td", null, value);
      if (was !== null) cell.append(el("span", "was", ` (was ${was})`));
      tr.append(el("td", null, name), cell);
      target.append(tr);
    });
  }

  function paint() {
    const t = ticks[index];
    const flagged = new Set(t.flagged);
    boxes.forEach((box, pos) => {
      const n = data.nodes[pos];
      const s = STATUS[t.status[pos]] || "IDLE";
      box.dataset.status = s;
      box.querySelector(".tag").textContent = s;
      const ev = t.events[n.uid];
      const badge = box.querySelector(".ev");
      badge.textContent = ev || "";
      badge.dataset.outcome = ev || "";
      badge.hidden = !ev;
      if (ev) box.dataset.event = `${n.name}:${ev}`; else delete box.dataset.event;
      box.classList.toggle("flagged", flagged.has(n.uid));
      box.classList.toggle("pinned", pinned === n.uid);
    });
    cells.forEach((c, i) => c.classList.toggle("selected", i === index));
    $("slider").value = String(index);
    $("prev").disabled = index === 0;
    $("next").disabled = index === ticks.length - 1;
    $("ticklabel").textContent = `tick ${t.tick} of ${ticks[ticks.length - 1].tick}`;
    $("events").textContent = index === 0 && t.tick === 0 ? "initial state" :
      `${t.root}  ` + t.passes.map((p) => p.join(" ")).join(" / ");
    const notes = [];
    if (t.never_returns) notes.push("this tick never returns: BT.CPP loops in it forever");
    if (data.loop_start !== null && t.tick === data.loop_start) notes.push("the loop starts after this tick");
    if (data.loop_start !== null && index === ticks.length - 1) notes.push(`then back to the state after tick ${data.loop_start}, forever`);
    $("ticknote").textContent = notes.join("; ");
    table($("world"), t.world);
    table($("blackboard"), t.blackboard);
    paintProperty(t);
    showNode(pinned);
    document.body.dataset.tick = String(t.tick);
    const wanted = `#tick=${t.tick}`;
    if (location.hash !== wanted) history.replaceState(null, "", wanted);
  }

  function paintProperty(t) {
    const box = $("state");
    const others = $("others");
    others.replaceChildren();
    if (!data.property) { $("property").hidden = true; return; }
    $("propname").textContent = data.property;
    const m = t.monitors.find((r) => r.property === data.property);
    box.className = m ? m.state : "";
    box.textContent = !m ? `not observed at tick ${t.tick}` : m.state === "violated" ?
      `violated at tick ${m.since}` + (m.detail ? `: ${m.detail}` : m.node ? ` by ${m.node}` : "") :
      `${m.state} at tick ${t.tick}` + (m.state === "pending" ? ` (since tick ${m.since})` : "");
    // where it goes wrong, whatever tick is selected
    const last = ticks[ticks.length - 1];
    const v = ticks.map((x) => x.monitors.find((r) => r.property === data.property && r.state === "violated")).find(Boolean);
    $("where").textContent = v ? `violated at tick ${v.since}` + (v.detail ? `: ${v.detail}` : "") + (v.line ? ` (${v.line})` : "") :
      data.kind === "witness" ? `reached at tick ${last.tick}` :
      data.loop_start !== null ? (last.tick === data.loop_start + 1 ? `violated: tick ${last.tick} repeats` :
        `violated: ticks ${data.loop_start + 1} to ${last.tick} repeat`) + " forever and it stays pending" :
      data.focus !== null ? `violated at tick ${data.focus}` : "";
    t.monitors.filter((r) => r.property !== data.property).forEach((r) =>
      others.append(el("div", "muted", `${r.property}: ${r.state}` + (r.detail ? ` (${r.detail})` : ""))));
  }

  function select(i) {
    index = Math.max(0, Math.min(ticks.length - 1, i));
    paint();
  }

  function fromUrl() {
    const found = /(?:^|[#?&])tick=(\\d+)/.exec(location.hash) || /(?:^|[?&])tick=(\\d+)/.exec(location.search);
    if (!found) return null;
    const i = ticks.findIndex((t) => t.tick === Number(found[1]));
    return i < 0 ? null : i;
  }

  $("prev").addEventListener("click", () => select(index - 1));
  $("next").addEventListener("click", () => select(index + 1));
  $("tofocus").addEventListener("click", () => select(ticks.findIndex((t) => t.tick === data.focus)));
  $("slider").addEventListener("input", (e) => select(Number(e.target.value)));
  window.addEventListener("hashchange", () => { const i = fromUrl(); if (i !== null && i !== index) select(i); });
  document.addEventListener("keydown", (e) => {
    if (e.target === $("slider")) return;  // the slider moves itself with the arrows
    if (e.key === "ArrowLeft") select(index - 1);
    else if (e.key === "ArrowRight") select(index + 1);
    else if (e.key === "Home") select(0);
    else if (e.key === "End") select(ticks.length - 1);
    else return;
    e.preventDefault();
  });
  if (ticks.length) { const i = fromUrl(); select(i === null ? 0 : i); }
})();
</script>
</body>
</html>
"""
