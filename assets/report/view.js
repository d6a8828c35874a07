// The 3-D view of spider-gait report: the robot walking one cycle, drawn on
// a 2-D canvas with a hand-written perspective projection from the gait
// data embedded in the page (<script id="view-data">, src/report/view.rs).
//
// Controls: play/pause, a frame slider, a gait selector, drag to orbit.
// The address's hash #frame=N[&gait=NAME] opens frame N of that gait,
// paused (for screenshots); #...&selftest=1 also drives the slider and the
// play button through their own event handlers and writes what happened
// into the element #page-selftest (tests/report.rs reads it).
(function () {
  'use strict';
  var gaits = JSON.parse(document.getElementById('view-data').textContent);
  var canvas = document.getElementById('view-canvas');
  // The self-test reads the canvas back; tell the browser so.
  var ctx = canvas.getContext('2d', { willReadFrequently: /selftest=1/.test(location.hash) });
  var select = document.getElementById('view-gait');
  var play = document.getElementById('view-play');
  var slider = document.getElementById('view-frame');
  var output = document.getElementById('view-frame-out');
  var phaseText = document.getElementById('view-phase');

  // The plots' leg colours (src/plot/chart.rs LEG_COLORS).
  var LEG = ['#d62728', '#1f77b4', '#2ca02c', '#9467bd'];
  var BACKGROUND = '#eef3f8';
  var state = { gait: 0, frame: 0, playing: true, azimuth: -1.05, elevation: 0.42, last: null, carry: 0 };

  // The box around everything a gait's cycle draws, for a fixed camera.
  function bounds(g) {
    var lo = [Infinity, Infinity, 0], hi = [-Infinity, -Infinity, 0];
    g.frames.forEach(function (f) {
      f.legs.forEach(function (leg) {
        if (!leg) { return; }
        leg.forEach(function (p) {
          for (var k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], p[k]); hi[k] = Math.max(hi[k], p[k]); }
        });
      });
    });
    if (!isFinite(lo[0])) { lo = [-100, -100, 0]; hi = [100, 100, 100]; }
    var centre = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2];
    var radius = 0;
    for (var k = 0; k < 3; k++) { radius = Math.max(radius, (hi[k] - lo[k]) / 2); }
    return { lo: lo, hi: hi, centre: centre, radius: Math.max(radius, 50) };
  }
  gaits.forEach(function (g) { g.box = bounds(g); });

  // Camera: looks at the box centre from azimuth/elevation; screen right
  // r, screen up u, towards the camera c.
  function camera() {
    var a = state.azimuth, e = state.elevation;
    return {
      r: [-Math.sin(a), Math.cos(a), 0],
      u: [-Math.sin(e) * Math.cos(a), -Math.sin(e) * Math.sin(a), Math.cos(e)],
      c: [Math.cos(e) * Math.cos(a), Math.cos(e) * Math.sin(a), Math.sin(e)]
    };
  }

  function projector(g) {
    var cam = camera(), box = g.box, w = canvas.width, h = canvas.height;
    var distance = box.radius * 5;
    var scale = Math.min(w, h) * 0.5 / box.radius;
    return function (p) {
      var d = [p[0] - box.centre[0], p[1] - box.centre[1], p[2] - box.centre[2]];
      var x = d[0] * cam.r[0] + d[1] * cam.r[1] + d[2] * cam.r[2];
      var y = d[0] * cam.u[0] + d[1] * cam.u[1] + d[2] * cam.u[2];
      var z = d[0] * cam.c[0] + d[1] * cam.c[1] + d[2] * cam.c[2];
      var k = distance / (distance - z);
      return [w / 2 + scale * k * x, h * 0.5 - scale * k * y, z];
    };
  }

  function path(points, close) {
    ctx.beginPath();
    points.forEach(function (p, i) { if (i === 0) { ctx.moveTo(p[0], p[1]); } else { ctx.lineTo(p[0], p[1]); } });
    if (close) { ctx.closePath(); }
  }

  function drawGround(g, P) {
    var box = g.box, step = 50;
    var x0 = Math.floor((box.lo[0] - 60) / step) * step, x1 = Math.ceil((box.hi[0] + 60) / step) * step;
    var y0 = Math.floor((box.lo[1] - 60) / step) * step, y1 = Math.ceil((box.hi[1] + 60) / step) * step;
    ctx.fillStyle = '#e3e9dc';
    path([P([x0, y0, 0]), P([x1, y0, 0]), P([x1, y1, 0]), P([x0, y1, 0])], true);
    ctx.fill();
    ctx.strokeStyle = '#c4cdbb';
    ctx.lineWidth = 1;
    for (var x = x0; x <= x1; x += step) { path([P([x, y0, 0]), P([x, y1, 0])]); ctx.stroke(); }
    for (var y = y0; y <= y1; y += step) { path([P([x0, y, 0]), P([x1, y, 0])]); ctx.stroke(); }
  }

  function drawBody(g, f, P) {
    var b = f.body, yaw = b[3] * Math.PI / 180, hl = g.body_mm[0] / 2, hw = g.body_mm[1] / 2;
    var c = Math.cos(yaw), s = Math.sin(yaw);
    function at(x, y) { return P([b[0] + c * x - s * y, b[1] + s * x + c * y, b[2]]); }
    ctx.fillStyle = 'rgba(70, 78, 88, 0.55)';
    ctx.strokeStyle = '#2b3036';
    ctx.lineWidth = 2;
    path([at(-hl, -hw), at(hl, -hw), at(hl, hw), at(-hl, hw)], true);
    ctx.fill();
    ctx.stroke();
    // The front: an arrow along the body's x axis.
    ctx.strokeStyle = '#ffffff';
    ctx.lineWidth = 2;
    path([at(hl * 0.2, 0), at(hl * 0.85, 0)]);
    ctx.stroke();
    path([at(hl * 0.65, -hw * 0.2), at(hl * 0.85, 0), at(hl * 0.65, hw * 0.2)]);
    ctx.stroke();
  }

  function drawLeg(i, leg, f, P) {
    var pts = leg.map(P);
    var swinging = f.swing === i + 1;
    // Shadow on the ground.
    ctx.strokeStyle = 'rgba(0, 0, 0, 0.12)';
    ctx.lineWidth = 4;
    path(leg.map(function (p) { return P([p[0], p[1], 0]); }));
    ctx.stroke();
    if (swinging) {
      ctx.strokeStyle = 'rgba(255, 196, 0, 0.85)';
      ctx.lineWidth = 14;
      ctx.lineJoin = 'round';
      ctx.lineCap = 'round';
      path(pts);
      ctx.stroke();
    }
    ctx.strokeStyle = LEG[i];
    ctx.lineWidth = swinging ? 6 : 4;
    ctx.lineJoin = 'round';
    ctx.lineCap = 'round';
    path(pts);
    ctx.stroke();
    ctx.fillStyle = '#2b3036';
    pts.slice(0, 3).forEach(function (p) { ctx.beginPath(); ctx.arc(p[0], p[1], 3, 0, 2 * Math.PI); ctx.fill(); });
    var foot = pts[3];
    ctx.beginPath();
    ctx.arc(foot[0], foot[1], 6, 0, 2 * Math.PI);
    if (f.stance[i]) { ctx.fillStyle = LEG[i]; ctx.fill(); } else { ctx.fillStyle = '#ffffff'; ctx.fill(); ctx.strokeStyle = LEG[i]; ctx.lineWidth = 2.5; ctx.stroke(); }
  }

  function drawAxes() {
    var cam = camera(), o = [canvas.width - 70, canvas.height - 50], len = 34;
    [['x', [1, 0, 0], '#b71c1c'], ['y', [0, 1, 0], '#1b5e20'], ['z', [0, 0, 1], '#0d47a1']].forEach(function (a) {
      var v = a[1];
      var x = v[0] * cam.r[0] + v[1] * cam.r[1] + v[2] * cam.r[2];
      var y = v[0] * cam.u[0] + v[1] * cam.u[1] + v[2] * cam.u[2];
      var end = [o[0] + len * x, o[1] - len * y];
      ctx.strokeStyle = a[2];
      ctx.lineWidth = 2;
      path([o, end]);
      ctx.stroke();
      ctx.fillStyle = a[2];
      ctx.fillText(a[0], end[0] + 3 * (x >= 0 ? 1 : -3), end[1] - 3 * (y >= 0 ? 1 : -3));
    });
  }

  function drawLegend(g, f) {
    ctx.font = 'bold 16px sans-serif';
    ctx.fillStyle = '#1d2329';
    ctx.textAlign = 'left';
    ctx.textBaseline = 'alphabetic';
    var what = f.phase + (f.swing ? ' of Leg' + f.swing : '');
    ctx.fillText(g.name + ': frame ' + state.frame + ' of ' + g.frames.length + ', ' + what + ', margin ' + f.margin.toFixed(1) + ' mm', 14, 24);
    ctx.font = '13px sans-serif';
    var y = canvas.height - 86;
    var names = ['Leg1 FR', 'Leg2 FL', 'Leg3 BL', 'Leg4 BR'];
    names.forEach(function (n, i) {
      ctx.fillStyle = LEG[i];
      ctx.fillRect(14, y + 16 * i - 9, 18, 5);
      ctx.fillStyle = '#1d2329';
      ctx.fillText(n + (f.swing === i + 1 ? ' (swinging)' : ''), 38, y + 16 * i - 3);
    });
    ctx.fillStyle = 'rgba(44, 160, 44, 0.35)';
    ctx.fillRect(14, y + 64 - 10, 18, 10);
    ctx.fillStyle = '#1d2329';
    ctx.fillText('support polygon, + centre of mass on the ground; grid 50 mm', 38, y + 64 - 2);
    ctx.font = '12px sans-serif';
    drawAxes();
  }

  function draw() {
    var g = gaits[state.gait];
    ctx.fillStyle = BACKGROUND;
    ctx.fillRect(0, 0, canvas.width, canvas.height);
    if (!g || g.frames.length === 0) { return; }
    var f = g.frames[state.frame];
    var P = projector(g);
    drawGround(g, P);
    if (f.support.length >= 3) {
      ctx.fillStyle = 'rgba(44, 160, 44, 0.28)';
      ctx.strokeStyle = '#2ca02c';
      ctx.lineWidth = 2;
      path(f.support.map(function (p) { return P([p[0], p[1], 0]); }), true);
      ctx.fill();
      ctx.stroke();
    }
    // The centre of mass over its projection.
    var com = P(f.com), ground = P([f.com[0], f.com[1], 0]);
    ctx.strokeStyle = '#000000';
    ctx.lineWidth = 2.5;
    path([[ground[0] - 7, ground[1]], [ground[0] + 7, ground[1]]]); ctx.stroke();
    path([[ground[0], ground[1] - 5], [ground[0], ground[1] + 5]]); ctx.stroke();
    // Legs behind the body first, then the body, then the legs in front.
    var order = [];
    f.legs.forEach(function (leg, i) {
      if (!leg) { return; }
      var depth = leg.reduce(function (s, p) { return s + P(p)[2]; }, 0) / leg.length;
      order.push([depth, i]);
    });
    order.sort(function (a, b) { return a[0] - b[0]; });
    var bodyDepth = P([f.body[0], f.body[1], f.body[2]])[2];
    order.forEach(function (o) { if (o[0] < bodyDepth) { drawLeg(o[1], f.legs[o[1]], f, P); } });
    drawBody(g, f, P);
    order.forEach(function (o) { if (o[0] >= bodyDepth) { drawLeg(o[1], f.legs[o[1]], f, P); } });
    ctx.setLineDash([4, 4]);
    ctx.strokeStyle = '#000000';
    ctx.lineWidth = 1.5;
    path([com, ground]);
    ctx.stroke();
    ctx.setLineDash([]);
    ctx.fillStyle = '#000000';
    ctx.beginPath();
    ctx.arc(com[0], com[1], 5, 0, 2 * Math.PI);
    ctx.fill();
    drawLegend(g, f);
  }

  function showFrame() {
    var g = gaits[state.gait];
    var n = g ? g.frames.length : 0;
    slider.max = String(Math.max(n - 1, 0));
    slider.value = String(state.frame);
    output.textContent = 'frame ' + state.frame + ' of ' + n;
    if (g && n > 0) {
      var f = g.frames[state.frame];
      phaseText.textContent = f.phase + (f.swing ? ' of Leg' + f.swing : '') + ', margin ' + f.margin.toFixed(1) + ' mm';
    }
    play.textContent = state.playing ? 'Pause' : 'Play';
    play.setAttribute('aria-pressed', state.playing ? 'true' : 'false');
    draw();
  }

  function setGait(i) {
    state.gait = Math.max(0, Math.min(i, gaits.length - 1));
    var n = gaits[state.gait] ? gaits[state.gait].frames.length : 0;
    state.frame = Math.min(state.frame, Math.max(n - 1, 0));
    select.value = gaits[state.gait] ? gaits[state.gait].name : '';
  }

  // #frame=N&gait=NAME: that frame of that gait, paused.
  function fromHash() {
    var params = {};
    location.hash.replace(/^#/, '').split('&').forEach(function (kv) {
      var at = kv.indexOf('=');
      if (at > 0) { params[decodeURIComponent(kv.slice(0, at))] = decodeURIComponent(kv.slice(at + 1)); }
    });
    if (params.gait !== undefined) {
      var i = gaits.findIndex(function (g) { return g.name === params.gait; });
      if (i >= 0) { setGait(i); }
    }
    if (params.frame !== undefined) {
      var n = gaits[state.gait] ? gaits[state.gait].frames.length : 0;
      var k = parseInt(params.frame, 10);
      if (isFinite(k)) { state.frame = Math.max(0, Math.min(k, Math.max(n - 1, 0))); }
      state.playing = false;
    }
    return params;
  }

  select.addEventListener('change', function () {
    setGait(gaits.findIndex(function (g) { return g.name === select.value; }));
    showFrame();
  });
  play.addEventListener('click', function () {
    state.playing = !state.playing;
    state.last = null;
    showFrame();
  });
  slider.addEventListener('input', function () {
    state.frame = parseInt(slider.value, 10) || 0;
    state.playing = false;
    showFrame();
  });
  var drag = null;
  canvas.addEventListener('pointerdown', function (ev) {
    drag = [ev.clientX, ev.clientY];
    if (canvas.setPointerCapture) { canvas.setPointerCapture(ev.pointerId); }
  });
  canvas.addEventListener('pointermove', function (ev) {
    if (!drag) { return; }
    state.azimuth -= (ev.clientX - drag[0]) * 0.01;
    state.elevation = Math.max(0.05, Math.min(1.5, state.elevation + (ev.clientY - drag[1]) * 0.01));
    drag = [ev.clientX, ev.clientY];
    draw();
  });
  ['pointerup', 'pointercancel'].forEach(function (t) { canvas.addEventListener(t, function () { drag = null; }); });
  window.addEventListener('hashchange', function () { fromHash(); showFrame(); });

  function tick(now) {
    var g = gaits[state.gait];
    if (state.playing && g && g.frames.length > 0) {
      if (state.last !== null) {
        state.carry += now - state.last;
        var steps = Math.floor(state.carry / g.period_ms);
        if (steps > 0) {
          state.carry -= steps * g.period_ms;
          state.frame = (state.frame + steps) % g.frames.length;
          showFrame();
        }
      }
      state.last = now;
    } else {
      state.last = null;
    }
    window.requestAnimationFrame(tick);
  }

  // What a pixel-level look at the canvas gives: a checksum and the count
  // of pixels that are not the background.
  function canvasState() {
    var d = ctx.getImageData(0, 0, canvas.width, canvas.height).data, sum = 0, drawn = 0;
    for (var i = 0; i < d.length; i += 4) {
      sum = (sum * 31 + d[i] * 7 + d[i + 1] * 3 + d[i + 2]) % 2147483647;
      if (d[i] !== 0xee || d[i + 1] !== 0xf3 || d[i + 2] !== 0xf8) { drawn++; }
    }
    return { sum: sum, drawn: drawn, pixels: d.length / 4 };
  }

  // Drives the controls through their own handlers and reports.
  function selftest() {
    var lines = [], ok = true;
    function check(cond, what) { lines.push((cond ? 'ok ' : 'FAILED ') + what); ok = ok && cond; }
    var g = gaits[state.gait], n = g.frames.length, k = Math.floor(n / 3);
    slider.value = '0';
    slider.dispatchEvent(new Event('input', { bubbles: true }));
    var a = canvasState(), textA = output.textContent;
    slider.value = String(k);
    slider.dispatchEvent(new Event('input', { bubbles: true }));
    var b = canvasState(), textB = output.textContent;
    check(a.drawn > a.pixels / 20, 'the canvas is drawn at frame 0 (' + a.drawn + ' of ' + a.pixels + ' pixels not background)');
    check(a.sum !== b.sum, 'moving the slider from 0 to ' + k + ' changes the canvas');
    check(state.frame === k && textA !== textB, 'the frame display follows the slider: "' + textA + '" then "' + textB + '"');
    var before = state.playing;
    play.click();
    var toggled = state.playing !== before && play.getAttribute('aria-pressed') === String(state.playing);
    play.click();
    check(toggled && state.playing === before, 'the play button toggles playing and back');
    var el = document.getElementById('page-selftest');
    el.hidden = false;
    el.setAttribute('data-result', ok ? 'pass' : 'fail');
    el.textContent = lines.join('\n');
  }

  if (gaits.length === 0) {
    play.disabled = true;
    slider.disabled = true;
  }
  // The first gait of the page, or forward where it is one of them.
  setGait(Math.max(0, gaits.findIndex(function (g) { return g.name === 'forward'; })));
  var params = fromHash();
  showFrame();
  if (params.selftest === '1' && gaits.length > 0) { selftest(); }
  window.requestAnimationFrame(tick);
})();
