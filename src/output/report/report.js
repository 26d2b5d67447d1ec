// The run report of `dps report` (written for dps; no library). It reads the JSON block
// `#data` and builds: the header, the excitation timeline (canvas), the table of executions
// with each one's candidates and reasons, and the learned graph (SVG, pan/zoom).
(function () {
  'use strict';
  var marks = [];
  function mark(name) { marks.push(name + ':' + Math.round(performance.now())); }
  mark('start');
  var D = JSON.parse(document.getElementById('data').textContent);
  mark('parsed');
  var S = D.strings;
  var MODES = ['single', 'reflex', 'motor'];
  var PALETTE = ['#1f77b4', '#ff7f0e', '#2ca02c', '#d62728', '#9467bd', '#8c564b', '#e377c2',
    '#17becf', '#bcbd22', '#7f7f7f'];
  // A step row: [n, stage, id, actions, mode, excitation, ok, learned, candidates (7 each),
  // winner, all candidates, why, outcome, changes, members]; strings are indexes into
  // `D.strings`, scores whole ten-thousandths.
  var steps = D.steps;
  steps.forEach(function (s) {
    s[5] /= 1e4;
    var c = s[8];
    for (var j = 0; j < c.length; j += 7) {
      for (var k = 2; k < 7; k++) c[j + k] /= 1e4;
    }
    for (k = 11; k <= 13; k++) s[k] = s[k].map(function (i) { return S[i]; });
  });

  function el(tag, attrs, text) {
    var e = document.createElement(tag);
    for (var k in (attrs || {})) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    return e;
  }
  function esc(s) {
    return String(s).replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;');
  }
  function f4(x) { return x === null || x === undefined ? '' : Number(x).toFixed(4); }
  function isChain(idIdx) { return S[idIdx].charAt(0) === 'c'; }

  // ---- header ----
  var top = el('header');
  top.appendChild(el('h1', {}, D.title));
  if (D.header) {
    D.header.text.split('\n').forEach(function (l) { top.appendChild(el('div', {}, l)); });
    var h = D.header.fields;
    var r = Object.keys(h.readings).map(function (k) {
      return k + '=' + h.readings[k] + (k in h.switched ? ' (set)' : '');
    });
    top.appendChild(el('div', { 'class': 'muted small' }, 'readings: ' + r.join(', ')));
  } else {
    top.appendChild(el('div', { 'class': 'muted' },
      'This trace has no header (format version 1): weights and readings are unknown.'));
  }
  var ends = el('div', { id: 'stage-ends' });
  ends.textContent = 'how they ended: ' + (D.ends.length ? D.ends.map(function (e) {
    return e.stage + ' ' + e.steps + ' executions, ' +
      (e.reason === 'condition' ? 'its condition held' : 'its limit was reached');
  }).join('; ') : 'none ended (the run stopped early)');
  top.appendChild(ends);
  document.body.appendChild(top);

  mark('header');
  // ---- timeline ----
  var sec = el('section');
  sec.appendChild(el('h2', {}, 'Excitation per execution'));
  var controls = el('div', { 'class': 'controls small muted' });
  controls.innerHTML = 'wheel: zoom · drag: pan · click: open the execution · double-click: all';
  sec.appendChild(controls);
  var canvas = el('canvas', { id: 'timeline' });
  sec.appendChild(canvas);
  var legend = el('div', { 'class': 'legend small' });
  sec.appendChild(legend);
  document.body.appendChild(sec);

  // The ten ids chosen most often get colours; every other candidate is a grey dot.
  var chosen = {};
  steps.forEach(function (s) { chosen[s[2]] = (chosen[s[2]] || 0) + 1; });
  var colourOf = {};
  Object.keys(chosen).sort(function (a, b) { return chosen[b] - chosen[a] || a - b; })
    .slice(0, PALETTE.length).forEach(function (id, i) { colourOf[id] = PALETTE[i]; });
  Object.keys(colourOf).forEach(function (id) {
    var s = el('span');
    s.innerHTML = '<i class="sw" style="background:' + colourOf[id] + '"></i>' + esc(S[id]) +
      ' (' + chosen[id] + '×)';
    legend.appendChild(s);
  });
  var lo = 0, hi = 0;
  steps.forEach(function (s) {
    var c = s[8];
    for (var j = 2; j < c.length; j += 7) { lo = Math.min(lo, c[j]); hi = Math.max(hi, c[j]); }
    lo = Math.min(lo, s[5]); hi = Math.max(hi, s[5]);
  });
  if (hi - lo < 1e-9) hi = lo + 1;
  var view = { a: 0, b: Math.max(steps.length - 1, 1) };
  var selected = -1;
  var PAD = { l: 46, r: 10, t: 10, b: 22 };

  function draw() {
    var w = canvas.clientWidth, hgt = canvas.clientHeight, dpr = window.devicePixelRatio || 1;
    canvas.width = w * dpr; canvas.height = hgt * dpr;
    var g = canvas.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.clearRect(0, 0, w, hgt);
    var pw = w - PAD.l - PAD.r, ph = hgt - PAD.t - PAD.b;
    var X = function (i) { return PAD.l + (i - view.a) / (view.b - view.a || 1) * pw; };
    var Y = function (v) { return PAD.t + (1 - (v - lo) / (hi - lo)) * ph; };
    g.strokeStyle = '#ddd'; g.fillStyle = '#666'; g.font = '11px sans-serif';
    for (var t = 0; t <= 4; t++) {
      var v = lo + (hi - lo) * t / 4;
      g.beginPath(); g.moveTo(PAD.l, Y(v)); g.lineTo(w - PAD.r, Y(v)); g.stroke();
      g.fillText(v.toFixed(2), 4, Y(v) + 4);
    }
    var first = Math.max(0, Math.floor(view.a)), last = Math.min(steps.length - 1, Math.ceil(view.b));
    // stage boundaries
    g.strokeStyle = '#bbb'; g.setLineDash([4, 4]);
    for (var i = Math.max(first, 1); i <= last; i++) {
      if (steps[i][1] !== steps[i - 1][1]) {
        g.beginPath(); g.moveTo(X(i - 0.5), PAD.t); g.lineTo(X(i - 0.5), PAD.t + ph); g.stroke();
        g.fillText(S[steps[i][1]], X(i - 0.5) + 3, PAD.t + 10);
      }
    }
    g.setLineDash([]);
    var tickEvery = Math.max(1, Math.pow(10, Math.floor(Math.log10((last - first + 1) / 5 || 1))));
    g.fillStyle = '#666';
    for (i = Math.ceil(first / tickEvery) * tickEvery; i <= last; i += tickEvery) {
      g.fillText(String(steps[i][0]), X(i) - 6, hgt - 6);
    }
    var perPixel = (last - first + 1) / pw;
    if (perPixel <= 0.34) {
      // Few executions on screen: every candidate, coloured lines for the most chosen.
      var prev = {};
      for (i = first; i <= last; i++) {
        var c = steps[i][8], seen = {};
        for (var j = 0; j < c.length; j += 7) {
          var id = c[j], x = X(i), y = Y(c[j + 2]);
          if (colourOf[id]) {
            if (prev[id] && prev[id][0] === i - 1 && !seen[id]) {
              g.strokeStyle = colourOf[id]; g.lineWidth = 1.5;
              g.setLineDash(isChain(id) ? [3, 3] : []);
              g.beginPath(); g.moveTo(prev[id][1], prev[id][2]); g.lineTo(x, y); g.stroke();
            }
            if (!seen[id]) prev[id] = [i, x, y];
            seen[id] = 1;
            g.fillStyle = colourOf[id];
          } else {
            g.fillStyle = '#bbb';
          }
          g.beginPath(); g.arc(x, y, 2, 0, 7); g.fill();
        }
      }
      g.setLineDash([]); g.lineWidth = 1.5;
      for (i = first; i <= last; i++) {
        g.strokeStyle = steps[i][6] ? '#000' : '#d00';
        g.beginPath(); g.arc(X(i), Y(steps[i][5]), 5, 0, 7); g.stroke();
      }
    } else {
      // More executions than pixels: per pixel column, the range of all candidates (grey)
      // and of the winners (black; red where one failed).
      var cols = {};
      for (i = first; i <= last; i++) {
        var px = Math.round(X(i)), col = cols[px];
        if (!col) col = cols[px] = [Infinity, -Infinity, Infinity, -Infinity, false];
        c = steps[i][8];
        for (j = 2; j < c.length; j += 7) { col[0] = Math.min(col[0], c[j]); col[1] = Math.max(col[1], c[j]); }
        col[2] = Math.min(col[2], steps[i][5]); col[3] = Math.max(col[3], steps[i][5]);
        if (!steps[i][6]) col[4] = true;
      }
      g.lineWidth = 1;
      Object.keys(cols).forEach(function (px) {
        var col = cols[px];
        if (col[0] <= col[1]) {
          g.strokeStyle = '#ccc'; g.beginPath(); g.moveTo(+px + 0.5, Y(col[0])); g.lineTo(+px + 0.5, Y(col[1])); g.stroke();
        }
        g.strokeStyle = col[4] ? '#d00' : '#000';
        g.beginPath(); g.moveTo(+px + 0.5, Y(col[2]) + 1); g.lineTo(+px + 0.5, Y(col[3]) - 1); g.stroke();
      });
    }
    if (selected >= 0 && selected >= first && selected <= last) {
      g.strokeStyle = '#06c'; g.lineWidth = 1;
      g.beginPath(); g.moveTo(X(selected), PAD.t); g.lineTo(X(selected), PAD.t + ph); g.stroke();
    }
  }
  function stepAt(px) {
    var pw = canvas.clientWidth - PAD.l - PAD.r;
    return Math.round(view.a + (px - PAD.l) / pw * (view.b - view.a));
  }
  var drag = null;
  canvas.addEventListener('wheel', function (e) {
    e.preventDefault();
    var rect = canvas.getBoundingClientRect(), at = stepAt(e.clientX - rect.left);
    var k = e.deltaY > 0 ? 1.25 : 0.8, n = steps.length - 1;
    var a = at - (at - view.a) * k, b = at + (view.b - at) * k;
    if (b - a < 4) return;
    view.a = Math.max(0, a); view.b = Math.min(Math.max(n, 1), b);
    draw();
  }, { passive: false });
  canvas.addEventListener('mousedown', function (e) { drag = { x: e.clientX, a: view.a, b: view.b, moved: false }; });
  window.addEventListener('mousemove', function (e) {
    if (!drag) return;
    var pw = canvas.clientWidth - PAD.l - PAD.r, dx = (e.clientX - drag.x) / pw * (drag.b - drag.a);
    if (Math.abs(e.clientX - drag.x) > 3) drag.moved = true;
    var span = drag.b - drag.a, n = Math.max(steps.length - 1, 1);
    view.a = Math.min(Math.max(0, drag.a - dx), n - span); view.b = view.a + span;
    draw();
  });
  window.addEventListener('mouseup', function (e) {
    if (drag && !drag.moved) {
      var rect = canvas.getBoundingClientRect(), i = stepAt(e.clientX - rect.left);
      if (i >= 0 && i < steps.length) select(i, true);
    }
    drag = null;
  });
  // Hovering says which execution is under the pointer and what won it.
  var tip = el('div', { id: 'tip' });
  tip.style.display = 'none';
  sec.appendChild(tip);
  canvas.addEventListener('mousemove', function (e) {
    if (drag) { tip.style.display = 'none'; return; }
    var rect = canvas.getBoundingClientRect(), i = stepAt(e.clientX - rect.left);
    if (i < 0 || i >= steps.length) { tip.style.display = 'none'; return; }
    var s = steps[i];
    tip.textContent = 'step ' + s[0] + ' (' + S[s[1]] + '): ' + S[s[2]] + ' ' + S[s[3]] + ' at ' + f4(s[5]) +
      (s[6] ? '' : ', failed') + ' — ' + (s[10] || 0) + ' candidates';
    tip.style.left = (e.pageX + 12) + 'px';
    tip.style.top = (e.pageY + 12) + 'px';
    tip.style.display = '';
  });
  canvas.addEventListener('mouseleave', function () { tip.style.display = 'none'; });
  canvas.addEventListener('dblclick', function () { view.a = 0; view.b = Math.max(steps.length - 1, 1); draw(); });
  window.addEventListener('resize', draw);

  mark('timeline');
  // ---- executions ----
  sec = el('section');
  sec.appendChild(el('h2', {}, 'Executions'));
  var bar = el('div', { 'class': 'controls' });
  var filter = el('input', { id: 'filter', type: 'search', placeholder: 'filter: id, action, learned…', size: 30 });
  var stageSel = el('select', { id: 'stage-filter' });
  stageSel.appendChild(el('option', { value: '' }, 'every stage'));
  var stageNames = [];
  steps.forEach(function (s) { if (stageNames.indexOf(s[1]) < 0) stageNames.push(s[1]); });
  stageNames.forEach(function (i) { stageSel.appendChild(el('option', { value: S[i] }, S[i])); });
  var kindSel = el('select', { id: 'kind-filter' });
  ['', 'schema', 'chain', 'reflex', 'motor', 'failed', 'learned'].forEach(function (k) {
    kindSel.appendChild(el('option', { value: k }, k === '' ? 'every execution' : k));
  });
  var shown = el('span', { id: 'shown', 'class': 'muted' });
  [filter, stageSel, kindSel, shown].forEach(function (x) { bar.appendChild(x); });
  sec.appendChild(bar);
  var split = el('div', { 'class': 'split' });
  var wrap = el('div', { id: 'exec-wrap' });
  // Rows are built for the executions that pass the filter, PAGE at a time: a table of 10^4
  // rows costs the browser seconds of layout, and nobody reads them at once.
  var PAGE = 500;
  var matched = [], limit = PAGE, rowOf = {};
  var more = el('button', { id: 'more', type: 'button' });
  more.addEventListener('click', function () { limit += 2 * PAGE; render(); });
  function rowHtml(i) {
    var s = steps[i], chain = isChain(s[2]);
    return '<tr class="exec' + (chain ? ' chain' : '') + (s[6] ? '' : ' fail') + (i === selected ? ' sel' : '') +
      '" data-i="' + i + '"><td class="num">' + s[0] + '</td><td>' + esc(S[s[1]]) + '</td><td class="kind">' +
      (chain ? 'chain' : 'schema') + '</td><td>' + esc(S[s[2]]) + '</td><td>' + esc(S[s[3]]) +
      '</td><td>' + MODES[s[4]] + '</td><td class="num">' + f4(s[5]) + '</td><td class="ok">' +
      (s[6] ? '✓' : '✗') + '</td><td>' + esc(s[7]) + '</td></tr>';
  }
  function render() {
    var html = ['<table id="executions"><thead><tr><th>step</th><th>stage</th><th>kind</th><th>id</th>' +
      '<th>action(s)</th><th>mode</th><th class="num">excitation</th><th>ok</th><th>learned</th></tr></thead><tbody>'];
    var n = Math.min(limit, matched.length);
    for (var j = 0; j < n; j++) html.push(rowHtml(matched[j]));
    html.push('</tbody></table>');
    wrap.innerHTML = html.join('');
    rowOf = {};
    wrap.querySelectorAll('tr.exec').forEach(function (tr) { rowOf[tr.getAttribute('data-i')] = tr; });
    more.textContent = 'show ' + Math.min(2 * PAGE, matched.length - n) + ' more of ' + (matched.length - n);
    more.style.display = n < matched.length ? '' : 'none';
    shown.textContent = matched.length + ' of ' + steps.length + ' executions' +
      (n < matched.length ? ', the first ' + n + ' listed' : '');
  }
  var text = steps.map(function (s) {
    return (s[0] + ' ' + S[s[1]] + ' ' + S[s[2]] + ' ' + S[s[3]] + ' ' + MODES[s[4]] + ' ' + s[7]).toLowerCase();
  });
  function applyFilter() {
    var q = filter.value.trim().toLowerCase(), st = stageSel.value, k = kindSel.value;
    matched = [];
    for (var i = 0; i < steps.length; i++) {
      var s = steps[i], chain = isChain(s[2]);
      var ok = (!q || text[i].indexOf(q) >= 0) && (!st || S[s[1]] === st) &&
        (!k || (k === 'schema' && !chain) || (k === 'chain' && chain) || (k === MODES[s[4]]) ||
          (k === 'failed' && !s[6]) || (k === 'learned' && s[7] !== ''));
      if (ok) matched.push(i);
    }
    limit = PAGE;
    render();
  }
  [filter, stageSel, kindSel].forEach(function (x) { x.addEventListener('input', applyFilter); });
  wrap.addEventListener('click', function (e) {
    var tr = e.target.closest('tr.exec');
    if (tr) select(+tr.getAttribute('data-i'), false);
  });
  var detail = el('div', { id: 'detail' });
  detail.innerHTML = '<span class="muted">Click an execution (or a point of the timeline) for every candidate and why the winner won.</span>';
  var left = el('div');
  left.appendChild(wrap);
  left.appendChild(more);
  split.appendChild(left);
  split.appendChild(detail);
  sec.appendChild(split);
  document.body.appendChild(sec);

  function select(i, scroll) {
    if (selected >= 0 && rowOf[selected]) rowOf[selected].classList.remove('sel');
    selected = i;
    if (scroll && !rowOf[i]) {
      // Chosen on the timeline beyond the listed rows: list up to it (if the filter passes it).
      var at = matched.indexOf(i);
      if (at >= limit) { limit = at + 1; render(); }
    }
    if (rowOf[i]) {
      rowOf[i].classList.add('sel');
      if (scroll) rowOf[i].scrollIntoView({ block: 'nearest' });
    }
    var s = steps[i], c = s[8];
    var out = ['<b>step ' + s[0] + '</b> (stage ' + esc(S[s[1]]) + '): ' + (isChain(s[2]) ? 'chain ' : 'schema ') +
      esc(S[s[2]]) + ' [' + esc(S[s[3]]) + '], ' + MODES[s[4]] + ', ' + (s[6] ? 'succeeded' : 'failed') +
      ', excitation ' + f4(s[5])];
    if (s[15]) {
      out.push('<div class="small">weights (adapted): similarity ' + f4(s[15][0]) + ' novelty ' + f4(s[15][1]) +
        ' object ' + f4(s[15][2]) + ' schema ' + f4(s[15][3]) + '</div>');
    }
    out.push('<div><b>why</b><ul>' + s[11].map(function (w) { return '<li>' + esc(w) + '</li>'; }).join('') + '</ul></div>');
    out.push('<div>' + s[12].map(esc).join('<br>') + '</div>');
    if (s[13].length) out.push('<div class="small">changed: ' + esc(s[13].join('; ')) + '</div>');
    out.push('<table class="cands"><thead><tr><th></th><th>id</th><th>action(s)</th><th class="num">excitation</th>' +
      '<th class="num">similarity</th><th class="num">novelty</th><th class="num">habituation</th><th class="num">λ</th></tr></thead><tbody>');
    for (var j = 0; j < c.length; j += 7) {
      var win = j / 7 === s[9];
      out.push('<tr class="cand' + (win ? ' win' : '') + '"><td>' + (win ? '▶' : '') + '</td><td>' + esc(S[c[j]]) +
        '</td><td>' + esc(S[c[j + 1]]) + '</td>' + [2, 3, 4, 5, 6].map(function (k) {
          return '<td class="num">' + f4(c[j + k]) + '</td>';
        }).join('') + '</tr>');
    }
    out.push('</tbody></table>');
    if (s[10] > c.length / 7) {
      out.push('<div class="muted small">and ' + (s[10] - c.length / 7) + ' less excited candidates (this report keeps the ' +
        D.kept + ' most excited of each execution; `dps explain --step ' + s[0] + '` lists every one)</div>');
    }
    detail.innerHTML = out.join('');
    draw();
  }

  mark('table');
  // ---- graph ----
  sec = el('section');
  sec.appendChild(el('h2', {}, 'What was learned'));
  var gsplit = el('div', { 'class': 'split' });
  var NS = 'http://www.w3.org/2000/svg';
  var svg = document.createElementNS(NS, 'svg');
  svg.setAttribute('id', 'graph');
  var info = el('div', { id: 'node-info' });
  var G = D.graph;
  var nodeCount = 0;
  if (!G) {
    info.textContent = 'No graph: give the memory the run saved, `dps report TRACE --memory M`, or use `dps run … --report FILE`.';
  } else {
    info.innerHTML = '<span class="muted">Wheel: zoom · drag: pan · click a node. ' + G.nodes.length + ' schemas (unused bootstrap schemas left out), ' +
      G.chains.length + ' chains that ran' + (G.hidden_chains ? ', ' + G.hidden_chains + ' chains that never ran not shown' : '') +
      '. Solid arrows: post(a) leads to pre(b); dashed: a chain\'s members; dashed boxes: bootstrap; blue: generalised; filled orange: motor program.</span>';
    var root = document.createElementNS(NS, 'g');
    svg.appendChild(root);
    var defs = document.createElementNS(NS, 'defs');
    defs.innerHTML = '<marker id="arrow" viewBox="0 0 10 10" refX="10" refY="5" markerWidth="6" markerHeight="6" orient="auto"><path d="M0,0L10,5L0,10z" fill="#888"/></marker>';
    svg.appendChild(defs);
    var W = 200, H = 40, byId = {}, edgesOf = {};
    G.nodes.concat(G.chains).forEach(function (n) { byId[n.id] = n; edgesOf[n.id] = []; });
    var lines = document.createElementNS(NS, 'g');
    root.appendChild(lines);
    function line(a, b, cls) {
      var l = document.createElementNS(NS, 'line');
      l.setAttribute('x1', a.x + W); l.setAttribute('y1', a.y + H / 2);
      l.setAttribute('x2', b.x); l.setAttribute('y2', b.y + H / 2);
      if (cls === 'member') { l.setAttribute('x1', a.x); l.setAttribute('x2', b.x + W); }
      l.setAttribute('class', cls);
      if (cls === 'link') l.setAttribute('marker-end', 'url(#arrow)');
      lines.appendChild(l);
      edgesOf[a.id].push(l); edgesOf[b.id].push(l);
    }
    G.edges.forEach(function (e) { if (byId[e[0]] && byId[e[1]]) line(byId[e[0]], byId[e[1]], 'link'); });
    G.chains.forEach(function (c) { c.members.forEach(function (m) { if (byId[m]) line(c, byId[m], 'member'); }); });
    G.nodes.concat(G.chains).forEach(function (n) {
      var g = document.createElementNS(NS, 'g');
      var cls = 'node ' + n.kind + (n.bootstrap ? ' bootstrap' : '') + (n.generalised ? ' generalised' : '') + (n.motor ? ' motor' : '');
      g.setAttribute('class', cls);
      g.setAttribute('data-id', n.id);
      g.setAttribute('transform', 'translate(' + n.x + ',' + n.y + ')');
      var r = document.createElementNS(NS, 'rect');
      r.setAttribute('width', W); r.setAttribute('height', H); r.setAttribute('rx', n.kind === 'chain' ? 10 : 2);
      g.appendChild(r);
      var t1 = document.createElementNS(NS, 'text');
      t1.setAttribute('x', 6); t1.setAttribute('y', 15);
      var label = n.label.length > 30 ? n.label.slice(0, 29) + '…' : n.label;
      t1.textContent = n.id + '  ' + label;
      g.appendChild(t1);
      var t2 = document.createElementNS(NS, 'text');
      t2.setAttribute('x', 6); t2.setAttribute('y', 31); t2.setAttribute('fill', '#666');
      t2.textContent = n.successes + '/' + n.activations + ' ok' + (n.kind === 'schema' ? ', ' + n.pre.length + ' pre, ' + n.post.length + ' post' : ', ' + n.members.length + ' members');
      g.appendChild(t2);
      g.addEventListener('click', function (e) { e.stopPropagation(); showNode(n, g); });
      root.appendChild(g);
      nodeCount++;
    });
    var selNode = null;
    function list(title, xs) {
      return '<div><b>' + title + '</b>' + (xs.length ? '<ul>' + xs.map(function (x) { return '<li>' + esc(x) + '</li>'; }).join('') + '</ul>' : ' none') + '</div>';
    }
    function showNode(n, g) {
      if (selNode) { selNode.classList.remove('sel'); edgesOf[selNode.getAttribute('data-id')].forEach(function (l) { l.classList.remove('hi'); }); }
      selNode = g; g.classList.add('sel');
      edgesOf[n.id].forEach(function (l) { l.classList.add('hi'); });
      var h = '<b>' + esc(n.id) + '</b> ' + esc(n.label) + '<br>' + n.successes + ' successes in ' + n.activations + ' executions';
      if (n.kind === 'schema') {
        h += (n.bootstrap ? '; bootstrap' : '') + (n.generalised ? '; generalised' : '');
        h += list('preconditions', n.pre) + list('postconditions', n.post);
        var to = G.edges.filter(function (e) { return e[0] === n.id; }).map(function (e) { return e[1]; });
        var from = G.edges.filter(function (e) { return e[1] === n.id; }).map(function (e) { return e[0]; });
        h += list('leads to', to) + list('led to from', from);
      } else {
        h += n.motor ? '; a motor program' : '; a chain reflex';
        h += list('members', n.members.map(function (m) { return m + (byId[m] ? ' ' + byId[m].label : ''); }));
      }
      info.innerHTML = h;
    }
    // pan and zoom
    var tf = { x: 20, y: 20, k: 1 };
    var nodes = G.nodes.concat(G.chains);
    if (nodes.length) {
      var maxX = Math.max.apply(null, nodes.map(function (n) { return n.x; })) + W;
      var maxY = Math.max.apply(null, nodes.map(function (n) { return n.y; })) + H;
      tf.k = Math.min(1.5, Math.max(0.05, Math.min(((svg.clientWidth || 800) - 40) / maxX, 520 / maxY)));
    }
    var apply = function () { root.setAttribute('transform', 'translate(' + tf.x + ',' + tf.y + ') scale(' + tf.k + ')'); };
    apply();
    svg.addEventListener('wheel', function (e) {
      e.preventDefault();
      var rect = svg.getBoundingClientRect(), mx = e.clientX - rect.left, my = e.clientY - rect.top;
      var k = e.deltaY > 0 ? 0.8 : 1.25;
      tf.x = mx - (mx - tf.x) * k; tf.y = my - (my - tf.y) * k; tf.k *= k;
      apply();
    }, { passive: false });
    var pan = null;
    svg.addEventListener('mousedown', function (e) { pan = { x: e.clientX - tf.x, y: e.clientY - tf.y }; });
    window.addEventListener('mousemove', function (e) { if (pan) { tf.x = e.clientX - pan.x; tf.y = e.clientY - pan.y; apply(); } });
    window.addEventListener('mouseup', function () { pan = null; });
  }
  gsplit.appendChild(svg);
  gsplit.appendChild(info);
  sec.appendChild(gsplit);
  document.body.appendChild(sec);

  mark('graph');
  applyFilter();
  mark('filter');
  draw();
  mark('draw');
  // `report.html#step=12` opens execution 12; `#filter=grasp&kind=chain&stage=play` filters.
  var hash = decodeURIComponent((location.hash || '').slice(1));
  [['filter', filter], ['kind', kindSel], ['stage', stageSel]].forEach(function (p) {
    var m = new RegExp('(?:^|&)' + p[0] + '=([^&]*)').exec(hash);
    if (m) { p[1].value = m[1]; applyFilter(); }
  });
  var asked = /(?:^|&)step=(\d+)/.exec(hash);
  var open = asked ? steps.findIndex(function (s) { return s[0] === +asked[1]; }) : -1;
  if (open >= 0) select(open, true); else if (steps.length) select(0, false);
  mark('select');
  // Milliseconds from the start of navigation to a built page (tests/report.rs prints it).
  var ready = el('div', {
    id: 'ready', hidden: '', 'data-rows': wrap.querySelectorAll('tr.exec').length,
    'data-executions': steps.length, 'data-nodes': nodeCount,
    'data-ms': Math.round(performance.now()), 'data-marks': marks.join(' ')
  });
  document.body.appendChild(ready);
  document.body.setAttribute('data-ready', '1');
})();
