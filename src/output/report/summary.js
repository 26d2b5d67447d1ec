// The summary page of `dps report` for `dps eval --json` (worlds × settings) and
// `dps sweep --json` (one row per point). Written for dps; no library.
(function () {
  'use strict';
  var D = JSON.parse(document.getElementById('data').textContent);
  function el(tag, attrs, text) {
    var e = document.createElement(tag);
    for (var k in (attrs || {})) e.setAttribute(k, attrs[k]);
    if (text !== undefined) e.textContent = text;
    return e;
  }
  function esc(s) { return String(s).replace(/&/g, '&amp;').replace(/</g, '&lt;').replace(/>/g, '&gt;'); }
  function num(x) { return x === null || x === undefined ? '—' : (Math.round(x * 100) / 100); }
  // White to green with the rate.
  function shade(rate) {
    if (rate === null || isNaN(rate)) return '#fff';
    var g = Math.round(255 - 120 * rate), r = Math.round(255 - 200 * rate);
    return 'rgb(' + r + ',' + g + ',' + r + ')';
  }
  var top = el('header');
  top.appendChild(el('h1', {}, D.title));
  document.body.appendChild(top);
  var sec = el('section');
  var cells = 0;
  if (D.kind === 'eval') {
    var worlds = [], settings = [], at = {}, runs = [], total = null;
    D.rows.forEach(function (r) {
      var v = r.vary || 'as configured';
      if (r.type === 'world') {
        if (worlds.indexOf(r.file) < 0) worlds.push(r.file);
        if (settings.indexOf(v) < 0) settings.push(v);
        at[r.file + '\u0000' + v] = r;
      } else if (r.type === 'run') {
        runs.push(r);
      } else if (r.type === 'total') {
        total = r;
      }
    });
    if (total) {
      top.appendChild(el('div', {}, total.worlds + ' worlds, ' + total.runs + ' runs: the goal reached in play in ' +
        total.play_reached + ' of ' + total.goal_runs + ' (' + num(total.play_rate * 100) + ' %), reached again in exploit within the fewest actions + 2 in ' +
        total.exploit_within_fewest_plus_2 + ' (' + num(total.exploit_rate * 100) + ' % of those)'));
    }
    sec.appendChild(el('h2', {}, 'Worlds × settings'));
    sec.appendChild(el('div', { 'class': 'small muted' }, 'Each cell: runs that reached the goal in play / runs (median executions to it), and of those, reached again in exploit within fewest + 2. Shade: the play rate. Click a cell for its runs.'));
    var h = ['<table id="summary"><thead><tr><th>world</th>'];
    settings.forEach(function (s) { h.push('<th>' + esc(s) + '</th>'); });
    h.push('</tr></thead><tbody>');
    worlds.forEach(function (w) {
      h.push('<tr><td>' + esc(w) + '</td>');
      settings.forEach(function (s) {
        var r = at[w + '\u0000' + s];
        if (!r) { h.push('<td>—</td>'); return; }
        cells++;
        var rate = r.runs ? r.play_reached / r.runs : null;
        h.push('<td class="cell" data-world="' + esc(w) + '" data-setting="' + esc(s) + '" style="cursor:pointer;background:' + shade(r.play_goal ? rate : null) + '">' +
          (r.play_goal ? r.play_reached + '/' + r.runs + ' (' + num(r.play_executions.median) + ')' + ' · ' + r.exploit_within_fewest_plus_2 : 'no goal') +
          (r.errors ? ' · ' + r.errors + ' errors' : '') + '</td>');
      });
      h.push('</tr>');
    });
    h.push('</tbody></table>');
    var grid = el('div');
    grid.innerHTML = h.join('');
    sec.appendChild(grid);
    var detail = el('div', { id: 'runs' });
    sec.appendChild(detail);
    grid.addEventListener('click', function (e) {
      var td = e.target.closest('td.cell');
      if (!td) return;
      var w = td.getAttribute('data-world'), s = td.getAttribute('data-setting');
      var rs = runs.filter(function (r) { return r.file === w && (r.vary || 'as configured') === s; });
      var t = ['<h2>' + esc(w) + ' — ' + esc(s) + '</h2><table><thead><tr><th>seed</th><th>play reached</th><th>play executions</th><th>exploit reached</th><th>exploit actions</th><th>within fewest + 2</th><th>first exploit a chain</th><th>schemas</th><th>chains</th><th>motor programs</th><th>error</th></tr></thead><tbody>'];
      rs.forEach(function (r) {
        t.push('<tr><td>' + r.seed + '</td><td>' + (r.play_reached ? '✓' : '✗') + '</td><td>' + num(r.play_executions) + '</td><td>' +
          (r.exploit_reached ? '✓' : '✗') + '</td><td>' + num(r.exploit_actions) + '</td><td>' + (r.exploit_within_fewest_plus_2 ? '✓' : '✗') +
          '</td><td>' + (r.first_exploit_chain ? '✓' : '✗') + '</td><td>' + r.schemas + '</td><td>' + r.chains + '</td><td>' + r.motor_programs +
          '</td><td>' + esc(r.error || '') + '</td></tr>');
      });
      t.push('</tbody></table>');
      detail.innerHTML = t.join('');
    });
  } else {
    sec.appendChild(el('h2', {}, 'Sweep points'));
    var stages = [];
    D.rows.forEach(function (p) { p.stages.forEach(function (s) { if (stages.indexOf(s.stage) < 0) stages.push(s.stage); }); });
    var t = ['<table id="summary"><thead><tr><th>point</th><th>preset</th>'];
    stages.forEach(function (s) { t.push('<th>' + esc(s) + ': executions</th><th>chains</th><th>successes</th><th>first action(s)</th>'); });
    t.push('</tr></thead><tbody>');
    D.rows.forEach(function (p) {
      cells++;
      t.push('<tr class="cell"><td>' + esc(p.point) + '</td><td>' + esc(p.excitation || '') + '</td>');
      stages.forEach(function (name) {
        var s = p.stages.filter(function (x) { return x.stage === name; })[0];
        if (!s) { t.push('<td>—</td><td></td><td></td><td></td>'); return; }
        t.push('<td class="num" style="background:' + shade(s.executions ? s.successes / s.executions : null) + '">' + s.executions + '</td><td class="num">' + s.chains +
          '</td><td class="num">' + s.successes + '</td><td>' + esc((s.first || []).join(' → ')) + '</td>');
      });
      t.push('</tr>');
    });
    t.push('</tbody></table>');
    var box = el('div');
    box.innerHTML = t.join('');
    sec.appendChild(box);
  }
  document.body.appendChild(sec);
  var ready = el('div', { id: 'ready', hidden: '', 'data-cells': cells });
  document.body.appendChild(ready);
  document.body.setAttribute('data-ready', '1');
})();
