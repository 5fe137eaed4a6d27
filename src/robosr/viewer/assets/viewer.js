/* robosr run viewer: paper table, filters, episode list and step timelines, from the embedded data.
   Episodes are embedded as gzip'd base64 chunks and decoded (DecompressionStream) when opened. */
"use strict";
(function () {
  const DATA = JSON.parse(document.getElementById("robosr-data").textContent);
  const P = DATA.palette, RUNS = DATA.runs, PAIRS = DATA.pairs, TWO = RUNS.length === 2 && PAIRS !== null;
  const $ = id => document.getElementById(id);
  const esc = s => String(s === null || s === undefined ? "" : s).replace(/&/g, "&amp;").replace(/</g, "&lt;")
    .replace(/>/g, "&gt;").replace(/"/g, "&quot;");
  const fmt = x => (x === null || x === undefined || Number.isNaN(x)) ? "–" : Number(x).toFixed(2);
  const has = (o, k) => o !== null && o !== undefined && Object.prototype.hasOwnProperty.call(o, k);
  const spare = name => { const b = new TextEncoder().encode(name); let s = 0; for (const x of b) s += x; const v = Object.values(P.spare); return v[s % v.length]; };
  const colour = name => has(P.failure, name) ? P.failure[name] : has(P["class"], name) ? P["class"][name] : has(P.status, name) ? P.status[name] : spare(String(name));
  const title = f => has(P.failure_title, f) ? P.failure_title[f] : String(f).replace(/_/g, " ");
  const badge = (name, text) => name ? `<span class="badge" style="background:${colour(name)}">${esc(text || String(name).replace(/_/g, " "))}</span>` : "";
  const levelTitle = lv => has(DATA.level_titles, lv) ? DATA.level_titles[lv] : lv;
  const cellTitle = c => { const [s, l] = c.split("/"); return s + " " + levelTitle(l); };
  const state = {cell: "", cls: "", failure: "", diff: "", q: "", shown: 150, selected: null};
  const cache = new Map();

  function banner(msg) { const b = $("banner"); b.hidden = false; b.textContent = msg; }

  async function chunk(r, c) {
    const key = r + ":" + c;
    if (!cache.has(key)) {
      if (typeof DecompressionStream === "undefined") throw new Error("this browser has no DecompressionStream (needs Chrome 80+, Firefox 113+ or Safari 16.4+)");
      const bin = Uint8Array.from(atob(RUNS[r].chunks[c]), ch => ch.charCodeAt(0));
      const text = await new Response(new Blob([bin]).stream().pipeThrough(new DecompressionStream("gzip"))).text();
      cache.set(key, JSON.parse(text));
    }
    return cache.get(key);
  }
  async function episode(r, i) { const row = RUNS[r].rows[i]; return (await chunk(r, row.chunk))[row.k]; }

  // ---- summary table -------------------------------------------------------------------------
  function cellsOf() {
    const present = new Set();
    for (const run of RUNS) for (const row of run.rows) present.add(row.cell);
    return DATA.cells.filter(c => present.has(c)).concat([...present].filter(c => !DATA.cells.includes(c)).sort());
  }
  function stats(run, rows) {
    const n = rows.length, tp = rows.filter(r => r.tp !== null);
    const ok = rows.filter(r => r.cls === "true_success").length;
    return {n: n, task_progress: tp.length ? tp.reduce((a, r) => a + r.tp, 0) / tp.length : null, success_rate: n ? ok / n : null};
  }
  function cellStats(run, cell) {
    const s = run.summary && run.summary.cells && run.summary.cells[cell];
    if (s && typeof s.n === "number") return s;
    return stats(run, run.rows.filter(r => r.cell === cell));
  }
  const heat = t => t === null || t === undefined ? "#f4f4f4" : `hsl(${Math.round(120 * Math.max(0, Math.min(1, t)))},62%,80%)`;

  function renderSummary() {
    const cells = cellsOf();
    let h = '<table><tr><th class="name">Run</th><th class="name">Mode</th>';
    for (const c of cells) h += `<th>${esc(cellTitle(c))}</th>`;
    h += "<th>TP</th><th>SR</th><th>n</th></tr>";
    RUNS.forEach((run, r) => {
      const s = run.summary, priv = s ? s.privileged : false;
      h += `<tr><td class="name">${esc(run.label)}${priv ? " †" : ""}</td><td class="name">${esc(s ? s.mode : (run.config || {}).mode || "")}</td>`;
      for (const c of cells) {
        const cs = cellStats(run, c);
        const active = state.cell === c ? " active" : "";
        h += `<td class="cell${active}" data-cell="${esc(c)}" data-run="${r}" style="background:${heat(cs.n ? cs.task_progress : null)}">` +
          `${cs.n ? fmt(cs.task_progress) : "–"}<small>n=${cs.n || 0}</small></td>`;
      }
      const o = s && s.overall ? s.overall : stats(run, run.rows);
      h += `<td class="num" style="background:${heat(o.task_progress)}">${fmt(o.task_progress)}</td><td class="num">${fmt(o.success_rate)}</td><td class="num">${o.n}</td></tr>`;
    });
    h += "</table>";
    if (RUNS.some(r => r.summary && r.summary.privileged)) h += '<p class="hint">† privileged: the agent sees the evaluator\'s goal.</p>';
    $("summary-table").innerHTML = h;
    for (const td of document.querySelectorAll("#summary-table td.cell")) {
      td.addEventListener("click", () => { state.cell = state.cell === td.dataset.cell ? "" : td.dataset.cell; $("f-cell").value = state.cell; update(); });
    }
    let bars = "";
    RUNS.forEach(run => {
      const counts = {};
      for (const row of run.rows) if (row.failure) counts[row.failure] = (counts[row.failure] || 0) + 1;
      const total = run.rows.length || 1, order = Object.keys(P.failure);
      const keys = Object.keys(counts).sort((a, b) => (order.indexOf(a) + 1 || 99) - (order.indexOf(b) + 1 || 99));
      bars += `<div><div>${esc(run.label)}: ${run.rows.length - keys.reduce((a, k) => a + counts[k], 0)} true successes of ${run.rows.length}</div><div class="fbar">`;
      for (const k of keys) bars += `<span title="${esc(title(k))}: ${counts[k]}" style="width:${(100 * counts[k] / total).toFixed(2)}%;background:${colour(k)}"></span>`;
      bars += "</div></div>";
    });
    $("failure-bars").innerHTML = bars;
  }

  // ---- filters -------------------------------------------------------------------------------
  function options(sel, items, all) {
    sel.innerHTML = `<option value="">${esc(all)}</option>` + items.map(([v, t]) => `<option value="${esc(v)}">${esc(t)}</option>`).join("");
  }
  function allRows() { const out = []; RUNS.forEach((run, r) => run.rows.forEach(row => out.push([r, row]))); return out; }
  function setupFilters() {
    const rows = allRows();
    options($("f-cell"), cellsOf().map(c => [c, cellTitle(c)]), "all cells");
    const classes = [...new Set(rows.map(([, x]) => x.cls).filter(Boolean))];
    const order = Object.keys(P["class"]);
    classes.sort((a, b) => (order.indexOf(a) + 1 || 99) - (order.indexOf(b) + 1 || 99));
    options($("f-class"), classes.map(c => [c, c.replace(/_/g, " ")]), "all classes");
    const fails = [...new Set(rows.map(([, x]) => x.failure).filter(Boolean))];
    const forder = Object.keys(P.failure);
    fails.sort((a, b) => (forder.indexOf(a) + 1 || 99) - (forder.indexOf(b) + 1 || 99));
    options($("f-failure"), [["-", "none (true success)"]].concat(fails.map(f => [f, title(f)])), "all failures");
    let chips = "";
    for (const f of fails) chips += `<span class="chip" data-failure="${esc(f)}" style="background:${colour(f)}">${esc(title(f))}</span>`;
    $("chips").innerHTML = chips ? '<span class="hint">failure categories: </span>' + chips : '<span class="hint">no failures in this run</span>';
    for (const ch of document.querySelectorAll(".chip")) ch.addEventListener("click", () => {
      state.failure = state.failure === ch.dataset.failure ? "" : ch.dataset.failure; $("f-failure").value = state.failure; update();
    });
    if (TWO) {
      $("f-diff-label").hidden = false;
      options($("f-diff"), [["differ", "differing (outcome or commands)"], ["outcome", "different outcome"], ["steps", "same outcome, different commands"], ["same", "identical"]], "all tasks");
    }
    const bind = (id, key, ev) => $(id).addEventListener(ev, () => { state[key] = $(id).value; state.shown = 150; update(); });
    bind("f-cell", "cell", "change"); bind("f-class", "cls", "change"); bind("f-failure", "failure", "change");
    bind("f-diff", "diff", "change"); bind("f-search", "q", "input");
    $("f-reset").addEventListener("click", () => {
      Object.assign(state, {cell: "", cls: "", failure: "", diff: "", q: "", shown: 150});
      for (const id of ["f-cell", "f-class", "f-failure", "f-diff", "f-search"]) $(id).value = "";
      update();
    });
    $("more").addEventListener("click", () => { state.shown += 300; renderList(); });
  }
  function rowMatches(row) {
    if (!row) return false;
    if (state.cell && row.cell !== state.cell) return false;
    if (state.cls && row.cls !== state.cls) return false;
    if (state.failure === "-" && row.failure) return false;
    if (state.failure && state.failure !== "-" && row.failure !== state.failure) return false;
    if (state.q) {
      const q = state.q.toLowerCase();
      const hay = (row.instruction + " " + row.task_id + " " + row.family + " " + (row.number === null ? "" : row.number)).toLowerCase();
      if (!hay.includes(q)) return false;
    }
    return true;
  }
  function items() {
    if (!TWO) return RUNS[0].rows.filter(rowMatches).map(row => ({kind: "one", r: 0, row: row}));
    return PAIRS.filter(p => {
      if (state.diff === "differ" && !(p.diff === "outcome" || p.diff === "steps" || p.diff === "missing")) return false;
      if (state.diff && state.diff !== "differ" && p.diff !== state.diff) return false;
      return rowMatches(p.a === null ? null : RUNS[0].rows[p.a]) || rowMatches(p.b === null ? null : RUNS[1].rows[p.b]);
    }).map(p => ({kind: "pair", pair: p}));
  }

  // ---- episode list --------------------------------------------------------------------------
  let current = [];
  function outcomeCells(row) {
    if (!row) return '<td colspan="3" class="hint">not in run</td>';
    return `<td>${badge(row.cls)}</td><td>${row.failure ? badge(row.failure, title(row.failure)) : ""}</td><td class="num">${fmt(row.tp)}</td>`;
  }
  const ABBR = {true_success: "TS", false_positive: "FP", goal_error: "GE", planning_error: "PE"};
  function outcomeCell(row) {  // compact, for two runs side by side
    if (!row) return '<td class="hint">not in run</td>';
    const cls = row.cls ? `<span class="badge" title="${esc(row.cls.replace(/_/g, " "))}" style="background:${colour(row.cls)}">${esc(ABBR[row.cls] || row.cls)}</span>` : "";
    return `<td>${cls} ${row.failure ? badge(row.failure, title(row.failure)) : ""} <span class="num">${fmt(row.tp)}</span></td>`;
  }
  function renderList() {
    const total = RUNS.reduce((a, r) => a + r.rows.length, 0);
    $("f-count").textContent = `${current.length} of ${TWO ? PAIRS.length + " tasks" : total + " episodes"} shown`;
    let h;
    if (!TWO) h = "<tr><th>task</th><th>cell</th><th>class</th><th>failure</th><th>TP</th><th>steps</th><th>instruction</th></tr>";
    else h = '<caption class="hint">TS true success · FP false positive · GE goal error · PE planning error</caption>' + `<tr><th>task</th><th>cell</th><th>${esc(RUNS[0].label)}</th><th>${esc(RUNS[1].label)}</th><th>diff</th></tr>`;
    current.slice(0, state.shown).forEach((it, j) => {
      if (it.kind === "one") {
        const row = it.row, sel = state.selected && state.selected.kind === "one" && state.selected.row === row ? " selected" : "";
        h += `<tr class="ep${sel}" data-j="${j}"><td>${esc(row.number !== null ? row.number : row.task_id)}</td><td>${esc(cellTitle(row.cell))}</td>` +
          outcomeCells(row) + `<td class="num">${row.steps}</td><td class="instr">${esc(row.instruction)}</td></tr>`;
      } else {
        const p = it.pair, a = p.a === null ? null : RUNS[0].rows[p.a], b = p.b === null ? null : RUNS[1].rows[p.b], any = a || b;
        const sel = state.selected && state.selected.kind === "pair" && state.selected.pair === p ? " selected" : "";
        h += `<tr class="ep${sel}" data-j="${j}" title="${esc(any.instruction)}"><td>${esc(any.number !== null ? any.number : any.task_id)}</td><td>${esc(cellTitle(any.cell))}</td>` +
          outcomeCell(a) + outcomeCell(b) + `<td>${esc(p.diff)}</td></tr>`;
      }
    });
    $("episode-list").innerHTML = h;
    $("more").hidden = current.length <= state.shown;
    for (const tr of document.querySelectorAll("#episode-list tr.ep")) tr.addEventListener("click", () => open(current[Number(tr.dataset.j)]));
  }
  function update() {
    current = items();
    renderSummary();
    renderList();
  }

  // ---- one episode ---------------------------------------------------------------------------
  const KNOWN = new Set(["format", "version", "task_id", "number", "suite", "level", "family", "agent", "privileged", "mode", "seed",
    "max_steps", "instruction", "steps", "end_reason", "final_nodes", "final_edges", "official_progress", "official_success",
    "strict_progress", "strict_success", "official_met_any_step", "strict_met_any_step", "goal_subjects", "goal_targets", "moved",
    "error", "seconds", "agent_seconds", "scoring_seconds", "profile"]);
  const STEP_KNOWN = new Set(["index", "nodes", "edges", "reply", "command", "status", "reason", "message", "perturbation"]);
  const GOAL_KEYS = ["parsed_goal", "goal", "goal_text", "interpreted_goal"];
  function goalOf(o) { for (const k of GOAL_KEYS) if (has(o, k) && o[k] !== null && o[k] !== undefined) return [k, o[k]]; return null; }
  const show = v => typeof v === "string" ? v : JSON.stringify(v, null, 1);

  function sceneBlock(nodes, edges, prevNodes, prevEdges) {
    const ch = prevNodes ? robosrScene.changedNodes(prevNodes, prevEdges, nodes, edges) : new Set();
    const note = ch.size ? `<div class="changes">changed: ${[...ch].map(esc).join(", ")}</div>` : "";
    return note + `<div class="scene-wrap">${robosrScene.sceneSvg(nodes || [], edges || [], ch)}</div>`;
  }
  function corrections(steps) {
    // perturbation at turn i on object X -> the first later executed command that acts on X
    const out = {};
    steps.forEach((s, i) => {
      if (!s.perturbation || typeof s.perturbation.command !== "string") return;
      const obj = s.perturbation.command.split(/\s+/)[1];
      for (let j = i; j < steps.length; j++) {
        const c = steps[j].command;
        if (steps[j].status === "executed" && typeof c === "string" && c.split(/\s+/).includes(obj)) { out[i] = [obj, steps[j].index]; return; }
      }
      out[i] = [obj, null];
    });
    return out;
  }
  function stepCard(s, prev, r, fix) {
    const st = String(s.status), col = colour(st);
    let h = `<div class="step" id="s-${r}-${s.index}" data-status="${esc(st)}" style="border-left-color:${col}"><div class="head">` +
      `<b>step ${esc(s.index)}</b>${badge(st)}<span class="cmd">${esc(s.command === null || s.command === undefined ? "(no command)" : s.command)}</span></div>`;
    if (s.perturbation) {
      const note = !fix ? "" : fix[1] === null ? `; the agent never acted on ${esc(fix[0])} again` :
        `; the agent acted on ${esc(fix[0])} again at <a href="#s-${r}-${esc(fix[1])}">step ${esc(fix[1])}</a>`;
      h += `<div class="pert">perturbation before this observation: <b>${esc(s.perturbation.kind)}</b> — ${esc(s.perturbation.command)}${note}</div>`;
    }
    h += sceneBlock(s.nodes, s.edges, prev ? prev.nodes : null, prev ? prev.edges : null);
    h += `<pre class="reply">${esc(s.reply)}</pre>`;
    if (st !== "executed" && st !== "end" && (s.reason || s.message)) h += `<div class="why">${s.reason ? "<b>" + esc(s.reason) + "</b>: " : ""}${esc(s.message)}</div>`;
    const g = goalOf(s);
    if (g) h += `<div class="goal">${esc(g[0])}: ${esc(show(g[1]))}</div>`;
    const extra = Object.keys(s).filter(k => !STEP_KNOWN.has(k) && !GOAL_KEYS.includes(k));
    if (extra.length) h += `<details class="extra"><summary>other step fields (${extra.map(esc).join(", ")})</summary><pre>${esc(JSON.stringify(Object.fromEntries(extra.map(k => [k, s[k]])), null, 1))}</pre></details>`;
    return h + "</div>";
  }
  function episodeHtml(r, row, doc) {
    const steps = Array.isArray(doc.steps) ? doc.steps : [];
    let h = `<div class="episode" data-run="${r}" data-task="${esc(row.task_id)}"><div class="meta"><b>${esc(RUNS[r].label)}</b> · ${esc(row.task_id)}` +
      `${row.number !== null ? " (config " + esc(row.number) + ")" : ""} · ${esc(cellTitle(row.cell))} · ${esc(doc.family || "")} · mode ${esc(doc.mode || "")}` +
      `${doc.profile ? " · profile " + esc(doc.profile) : ""}</div>`;
    h += `<div class="instruction">“${esc(doc.instruction)}”</div>`;
    h += `<div class="meta">${badge(row.cls)} ${row.failure ? badge(row.failure, title(row.failure)) : ""} TP <b>${fmt(row.tp)}</b> (strict ${fmt(row.stp)}) · ended: <b>${esc(doc.end_reason)}</b> · ` +
      `${steps.length} turns, ${row.executed} executed, ${row.perturbations} perturbations${row.lenient ? " · classified leniently (newer record version)" : ""}</div>`;
    if (doc.error) h += `<div class="why">agent error: ${esc(doc.error)}</div>`;
    if ((doc.goal_subjects || []).length) h += `<div class="goal">evaluator goal: ${esc((doc.goal_subjects || []).join(", "))} → ${esc((doc.goal_targets || []).join(", "))}</div>`;
    const g = goalOf(doc);
    if (g) h += `<div class="goal">${esc(g[0])}: ${esc(show(g[1]))}</div>`;
    h += '<div class="strip">' + steps.map(s => `<a href="#s-${r}-${esc(s.index)}" data-step="${esc(s.index)}" style="background:${colour(String(s.status))}" title="${esc(s.status)}: ${esc(s.command)}">${esc(s.index)}</a>`).join("") +
      `<a href="#s-${r}-final" style="background:#444">end</a></div>`;
    h += '<div class="timeline">';
    const fixes = corrections(steps);
    steps.forEach((s, i) => { h += stepCard(s, i ? steps[i - 1] : null, r, fixes[i]); });
    const last = steps.length ? steps[steps.length - 1] : null;
    h += `<div class="step final" id="s-${r}-final"><div class="head"><b>final state</b>${badge(row.cls)}</div>` +
      sceneBlock(doc.final_nodes, doc.final_edges, last ? last.nodes : null, last ? last.edges : null) + "</div></div>";
    const extra = Object.keys(doc).filter(k => !KNOWN.has(k) && !GOAL_KEYS.includes(k));
    if (extra.length) h += `<details class="extra"><summary>other fields (${extra.map(esc).join(", ")})</summary><pre>${esc(JSON.stringify(Object.fromEntries(extra.map(k => [k, doc[k]])), null, 1))}</pre></details>`;
    return h + "</div>";
  }
  async function open(it) {
    state.selected = it;
    renderList();
    const view = $("episode-view");
    view.innerHTML = '<p class="hint">decoding…</p>';
    try {
      const parts = [];
      if (it.kind === "one") parts.push([it.r, it.row]);
      else { if (it.pair.a !== null) parts.push([0, RUNS[0].rows[it.pair.a]]); if (it.pair.b !== null) parts.push([1, RUNS[1].rows[it.pair.b]]); }
      const docs = await Promise.all(parts.map(([r, row]) => episode(r, row.i)));
      view.innerHTML = `<div class="views${parts.length === 2 ? " two" : ""}">` + parts.map(([r, row], j) => episodeHtml(r, row, docs[j])).join("") + "</div>";
      view.dataset.loaded = String(Date.now());
      history.replaceState(null, "", it.kind === "one" ? `#r${it.r}e${it.row.i}` : `#t${encodeURIComponent(it.pair.task_id)}`);
    } catch (e) {
      view.innerHTML = "";
      banner("could not open the episode: " + e.message);
      throw e;
    }
  }

  function meta() {
    const parts = RUNS.map(run => {
      const c = run.config || {}, n = run.rows.length;
      const profile = c.profile || (run.summary || {}).profile;
      return `<b>${esc(run.label)}</b> — ${esc(run.path)} · ${n} episodes · mode ${esc(c.mode || (run.summary || {}).mode || "?")}` +
        (profile ? ` · profile ${esc(profile)}` : "") + ` · seed ${esc(c.seed !== undefined ? c.seed : "?")}` +
        (c.instructions ? ` · instructions ${esc(c.instructions)}` : "") + (run.skipped ? ` · ${run.skipped} unreadable line(s) skipped` : "");
    });
    $("runs-meta").innerHTML = parts.join("<br>");
  }
  function fromHash() {
    const h = decodeURIComponent(location.hash.slice(1));
    let m = /^r(\d+)e(\d+)$/.exec(h);
    if (m && RUNS[+m[1]] && RUNS[+m[1]].rows[+m[2]] && !TWO) return open({kind: "one", r: +m[1], row: RUNS[+m[1]].rows[+m[2]]});
    m = /^t(.+)$/.exec(h);
    if (m && TWO) { const p = PAIRS.find(x => x.task_id === m[1]); if (p) return open({kind: "pair", pair: p}); }
    return null;
  }

  try {
    meta();
    setupFilters();
    update();
    fromHash();
    document.body.dataset.ready = "1";
  } catch (e) {
    banner("viewer failed: " + e.message);
    throw e;
  }
  window.robosrViewer = {open: open, state: state, update: update};
})();
