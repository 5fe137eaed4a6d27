/* The scene picture: a port of robosr/viewer/scene.py (layout + scene_svg), integer geometry so
   both write the same SVG text (the browser test compares them). Keep the two in step. */
"use strict";
(function (global) {
  const CH = 7, LABEL_H = 16, PAD = 6, GAP = 6, STACK_GAP = 2, LEAF_H = 22, LEAF_MIN_W = 40,
    CONT_MIN_W = 48, EMPTY_H = 14, ROOT_GAP = 24, MARGIN = 8;
  const NODE = /^([^()\s]+)(?:\(([a-z_]+)\))?$/;
  const EDGE = /^([^()\s]+)\(([a-z_]+)\)([^()\s]+)$/;
  const PART_ORDER = ["high", "top", "upper", "middle", "mid", "low", "bottom", "lower"];
  const COLOURS = {red: "#f4a3a3", yellow: "#f7e08a", blue: "#9ec5f0", green: "#a8dca8", white: "#f7f7f7",
    orange: "#f8c58c", black: "#9a9a9a", purple: "#cdb0e8", pink: "#f6bfd6", brown: "#cfae8c"};
  const FILL = {table: "#c8a878", hand: "#fde9d9", cabinet: "#dccfbb", drawer: "#f1e9dc"};
  const DEFAULT_FILL = "#e6e0d6";
  const has = (o, k) => Object.prototype.hasOwnProperty.call(o, k);

  function partRank(name, order) {
    const short = name.slice(name.lastIndexOf("/") + 1);
    for (let i = 0; i < PART_ORDER.length; i++) {
      const w = PART_ORDER[i];
      if (short.endsWith(w) || short.endsWith("_" + w)) return [i, order.indexOf(name)];
    }
    return [PART_ORDER.length, order.indexOf(name)];
  }

  function row(bs) {
    if (!bs.length) return [0, 0];
    let w = GAP * (bs.length - 1), h = 0;
    for (const b of bs) { w += b.bw; h = Math.max(h, b.bh); }
    return [w, h];
  }

  function measure(b) {
    const labelW = b.label.length * CH + 2 * PAD;
    const drawers = b.inside.filter(c => c.rel === null), contents = b.inside.filter(c => c.rel !== null);
    let colW = 0, colH = GAP * Math.max(drawers.length - 1, 0);
    for (const c of drawers) { colW = Math.max(colW, c.bw); colH += c.bh; }
    for (const c of drawers) { c.w = colW; c.bw = colW; }
    const [rowW, rowH] = row(contents);
    if (["cabinet", "drawer", "container", "hand"].includes(b.kind) || b.inside.length) {
      const contentW = colW + rowW + (drawers.length && contents.length ? GAP : 0);
      const contentH = Math.max(colH, rowH, EMPTY_H);
      b.w = Math.max(labelW, contentW + 2 * PAD, CONT_MIN_W);
      b.h = LABEL_H + contentH + PAD;
    } else {
      b.w = Math.max(labelW, LEAF_MIN_W);
      b.h = LEAF_H;
    }
    const [onW, onH] = row(b.on);
    if (b.kind === "table") b.w = Math.max(b.w, onW + 2 * PAD);
    b.bw = Math.max(b.w, onW);
    b.bh = b.h + (b.on.length ? onH + STACK_GAP : 0);
  }

  function place(b, x, y) {
    const [onW, onH] = row(b.on);
    b.x = x + Math.floor((b.bw - b.w) / 2);
    b.y = y + (b.on.length ? onH + STACK_GAP : 0);
    let cx = x + Math.floor((b.bw - onW) / 2);
    for (const c of b.on) { place(c, cx, y + onH - c.bh); cx += c.bw + GAP; }
    const drawers = b.inside.filter(c => c.rel === null), contents = b.inside.filter(c => c.rel !== null);
    cx = b.x + PAD;
    let cy = b.y + LABEL_H;
    for (const c of drawers) { place(c, cx, cy); cy += c.bh + GAP; }
    if (drawers.length) cx += Math.max(...drawers.map(c => c.bw)) + GAP;
    const floor = b.y + b.h - PAD;
    for (const c of contents) { place(c, cx, floor - c.bh); cx += c.bw + GAP; }
  }

  function layout(nodes, edges) {
    const names = [], states = Object.create(null), parent = Object.create(null), listed = new Set();
    for (const s of nodes) {
      const m = NODE.exec(s);
      if (m) listed.add(m[1]);
      if (m && !has(states, m[1])) { names.push(m[1]); states[m[1]] = m[2] === undefined ? null : m[2]; }
    }
    for (const s of edges) {
      const m = EDGE.exec(s);
      if (!m || m[2] === "part_of" || has(parent, m[1]) || m[1] === m[3]) continue;
      if (!has(states, m[3])) { names.push(m[3]); states[m[3]] = null; }
      if (!has(states, m[1])) { names.push(m[1]); states[m[1]] = null; }
      parent[m[1]] = [m[2], m[3]];
    }
    const known = new Set(names), parts = Object.create(null), partOf = new Set(), inside = Object.create(null), on = Object.create(null);
    for (const n of names) {
      const head = n.includes("/") ? n.slice(0, n.lastIndexOf("/")) : null;
      if (head !== null && known.has(head) && !has(parent, n)) {
        (parts[head] = parts[head] || []).push(n);
        partOf.add(n);
      }
    }
    for (const n of names) {
      if (!has(parent, n)) continue;
      const [rel, p] = parent[n], tgt = rel === "in" ? inside : on;
      (tgt[p] = tgt[p] || []).push(n);
    }
    const kind = n => {
      if (n === "table") return "table";
      if (n === "hand") return "hand";
      if (!listed.has(n)) return "missing";
      if (has(parts, n)) return "cabinet";
      if (partOf.has(n)) return "drawer";
      if (states[n] !== null || n.endsWith("box") || has(inside, n)) return "container";
      return "item";
    };
    const placed = new Set();
    const cmp = (a, b) => { const ra = partRank(a, names), rb = partRank(b, names); return ra[0] - rb[0] || ra[1] - rb[1]; };
    function build(n, rel) {
      placed.add(n);
      const short = partOf.has(n) ? n.slice(n.lastIndexOf("/") + 1) : n, st = states[n];
      const b = {id: n, label: short + (st ? " (" + st + ")" : ""), kind: kind(n), state: st, rel: rel,
        x: 0, y: 0, w: 0, h: 0, bw: 0, bh: 0, inside: [], on: []};
      for (const c of (parts[n] || []).slice().sort(cmp)) if (!placed.has(c)) b.inside.push(build(c, null));
      for (const c of inside[n] || []) if (!placed.has(c)) b.inside.push(build(c, "in"));
      for (const c of on[n] || []) if (!placed.has(c)) b.on.push(build(c, parent[c][0]));
      measure(b);
      return b;
    }
    const roots = [];
    const order = (known.has("table") ? ["table"] : []).concat(names.filter(n => n !== "table"));
    for (const n of order) if (!placed.has(n) && !has(parent, n) && !partOf.has(n)) roots.push(build(n, null));
    for (const n of names) if (!placed.has(n)) roots.push(build(n, null));
    let x = MARGIN, height = 0;
    for (const r of roots) height = Math.max(height, r.bh);
    for (const r of roots) { place(r, x, MARGIN + height - r.bh); x += r.bw + ROOT_GAP; }
    return {roots: roots, width: Math.max(x - ROOT_GAP + MARGIN, 2 * MARGIN), height: height + 2 * MARGIN};
  }

  function fill(b) {
    if (has(FILL, b.kind)) return FILL[b.kind];
    for (const w of b.id.split("_")) if (has(COLOURS, w)) return COLOURS[w];
    return DEFAULT_FILL;
  }

  const esc = s => s.replace(/&/g, "&amp;").replace(/</g, "&lt;").replace(/>/g, "&gt;").replace(/"/g, "&quot;");

  function svgBox(b, changed, out) {
    const isCh = changed.has(b.id);
    const cls = "obj " + b.kind + (isCh ? " changed" : "") + (b.state ? " " + b.state : "");
    const rel = b.rel ? ` data-rel="${esc(b.rel)}"` : "";
    out.push(`<g class="${cls}" data-id="${esc(b.id)}"${rel}>`);
    out.push(`<title>${esc(b.id)}${b.state ? " (" + b.state + ")" : ""}${b.rel ? " " + b.rel : ""}</title>`);
    const dash = b.kind === "missing" || (b.rel !== null && b.rel !== "in" && b.rel !== "on") ? ' stroke-dasharray="4 3"' : "";
    const stroke = isCh ? ' stroke="#e8590c" stroke-width="3"' : ' stroke="#444" stroke-width="1"';
    const f = fill(b);
    if ((b.kind === "container" || b.kind === "drawer") && b.state !== "closed") {
      out.push(`<rect x="${b.x}" y="${b.y}" width="${b.w}" height="${b.h}" fill="${f}" stroke="none"/>`);
      out.push(`<path d="M${b.x} ${b.y}V${b.y + b.h}H${b.x + b.w}V${b.y}" fill="none"${stroke}${dash}/>`);
    } else {
      out.push(`<rect x="${b.x}" y="${b.y}" width="${b.w}" height="${b.h}" rx="3" fill="${f}"${stroke}${dash}/>`);
    }
    if (b.state === "closed") out.push(`<rect x="${b.x}" y="${b.y}" width="${b.w}" height="4" fill="#555"/>`);
    const ty = (b.kind !== "item" && b.kind !== "missing") || b.inside.length ? b.y + 12 : b.y + Math.floor(b.h / 2) + 4;
    out.push(`<text x="${b.x + PAD}" y="${ty}">${esc(b.label)}</text>`);
    if (b.inside.length) { out.push('<g class="inside">'); for (const c of b.inside) svgBox(c, changed, out); out.push("</g>"); }
    if (b.on.length) { out.push('<g class="on">'); for (const c of b.on) svgBox(c, changed, out); out.push("</g>"); }
    out.push("</g>");
  }

  const STYLE = "text{font:11px monospace;fill:#222}.obj>title{display:none}";

  function sceneSvg(nodes, edges, changed) {
    const scene = layout(nodes, edges), ch = new Set(changed || []);
    const out = [`<svg xmlns="http://www.w3.org/2000/svg" class="scene" width="${scene.width}" height="${scene.height}" ` +
      `viewBox="0 0 ${scene.width} ${scene.height}"><style>${STYLE}</style>`];
    for (const r of scene.roots) svgBox(r, ch, out);
    out.push("</svg>");
    return out.join("");
  }

  function changedNodes(prevNodes, prevEdges, nodes, edges) {
    const loc = es => { const o = Object.create(null); for (const s of es) { const m = EDGE.exec(s); if (m && m[2] !== "part_of" && !has(o, m[1])) o[m[1]] = m[2] + "|" + m[3]; } return o; };
    const st = ns => { const o = Object.create(null); for (const s of ns) { const m = NODE.exec(s); if (m) o[m[1]] = m[2] === undefined ? null : m[2]; } return o; };
    const a = loc(prevEdges), b = loc(edges), sa = st(prevNodes), sb = st(nodes), out = new Set();
    for (const k of new Set([...Object.keys(a), ...Object.keys(b)])) if (a[k] !== b[k]) out.add(k);
    for (const k of new Set([...Object.keys(sa), ...Object.keys(sb)])) if ((has(sa, k) ? sa[k] : null) !== (has(sb, k) ? sb[k] : null)) out.add(k);
    return out;
  }

  global.robosrScene = {layout: layout, sceneSvg: sceneSvg, changedNodes: changedNodes};
})(window);
