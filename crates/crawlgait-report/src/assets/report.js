// The crawl animation and the page's self-check. Our own code; no library, no network.
(function () {
  "use strict";
  var body = document.body;
  window.addEventListener("error", function (e) { body.dataset.error = String(e.message); });
  var data = JSON.parse(document.getElementById("animation-data").textContent);
  var T = data.cycle_s, N = data.cycles, total = T * N;
  var shift = data.forward_m / data.unit_m;
  var frames = data.frames;
  var side = document.getElementById("side"), top = document.getElementById("top");
  var slider = document.getElementById("time"), button = document.getElementById("play");
  var clock = document.getElementById("clock"), segment = document.getElementById("segment");
  var FILL = ["rgba(120,144,180,0.45)", "rgba(90,110,140,0.6)", "rgba(40,70,120,0.75)"];

  // The extent of every outline over every frame and cycle (data units).
  var box = { x0: Infinity, x1: -Infinity, z0: 0, z1: -Infinity, y0: Infinity, y1: -Infinity };
  frames.forEach(function (f) {
    f.side.forEach(function (p) {
      for (var k = 0; k < p.length; k += 2) {
        box.x0 = Math.min(box.x0, p[k]); box.x1 = Math.max(box.x1, p[k] + (N - 1) * shift);
        box.z0 = Math.min(box.z0, p[k + 1]); box.z1 = Math.max(box.z1, p[k + 1]);
      }
    });
    f.top.forEach(function (p) {
      for (var k = 1; k < p.length; k += 2) {
        box.y0 = Math.min(box.y0, p[k]); box.y1 = Math.max(box.y1, p[k]);
      }
    });
  });
  var M = 30;
  var scale = Math.min((side.width - 2 * M) / (box.x1 - box.x0),
                       (side.height - 2 * M) / (box.z1 - box.z0),
                       (top.height - 2 * M) / (box.y1 - box.y0));
  function sx(x) { return M + (x - box.x0) * scale; }
  function sz(z) { return side.height - M - (z - box.z0) * scale; }
  function sy(y) { return top.height / 2 - (y - (box.y0 + box.y1) / 2) * scale; }

  function frameAt(t) {
    var k = Math.min(N - 1, Math.max(0, Math.floor(t / T)));
    var local = t - k * T, lo = 0, hi = frames.length - 1;
    while (hi - lo > 1) {
      var mid = (lo + hi) >> 1;
      if (frames[mid].t <= local) { lo = mid; } else { hi = mid; }
    }
    var i = (local - frames[lo].t <= frames[hi].t - local) ? lo : hi;
    return { frame: frames[i], cycle: k, index: i };
  }

  function polygon(ctx, p, dx, fx, fy) {
    ctx.beginPath();
    for (var k = 0; k < p.length; k += 2) {
      var X = fx(p[k] + dx), Y = fy(p[k + 1]);
      if (k === 0) { ctx.moveTo(X, Y); } else { ctx.lineTo(X, Y); }
    }
    ctx.closePath();
  }

  function ground(ctx, fy0, label) {
    ctx.fillStyle = "#fff"; ctx.fillRect(0, 0, ctx.canvas.width, ctx.canvas.height);
    ctx.font = "12px sans-serif"; ctx.fillStyle = "#666"; ctx.strokeStyle = "#bbb"; ctx.lineWidth = 1;
    var step = 0.1 / data.unit_m; // a tick every 100 mm
    for (var x = Math.ceil(box.x0 / step) * step; x <= box.x1; x += step) {
      ctx.beginPath(); ctx.moveTo(sx(x), fy0); ctx.lineTo(sx(x), fy0 + 6); ctx.stroke();
      ctx.fillText(Math.round(x * data.unit_m * 1000) + " mm", sx(x) + 2, fy0 + 16);
    }
    ctx.fillStyle = "#333"; ctx.fillText(label, 8, 16);
  }

  function draw(t) {
    var at = frameAt(t), f = at.frame, dx = at.cycle * shift;
    var c = side.getContext("2d");
    ground(c, sz(0), "side view (from the right), x forward, z up");
    c.strokeStyle = "#444"; c.lineWidth = 2;
    c.beginPath(); c.moveTo(0, sz(0)); c.lineTo(side.width, sz(0)); c.stroke();
    f.side.forEach(function (p, k) {
      polygon(c, p, dx, sx, sz); c.fillStyle = FILL[data.sides[k]]; c.fill();
      c.strokeStyle = "#223"; c.lineWidth = 0.8; c.stroke();
    });
    f.contacts.forEach(function (p) {
      c.fillStyle = "#d62728"; c.beginPath(); c.arc(sx(p[0] + dx), sz(p[2]), 5, 0, 2 * Math.PI); c.fill();
    });
    c.strokeStyle = "#000"; c.lineWidth = 2;
    var cx = sx(f.com[0] + dx), cz = sz(f.com[2]);
    c.beginPath(); c.moveTo(cx - 6, cz); c.lineTo(cx + 6, cz); c.moveTo(cx, cz - 6); c.lineTo(cx, cz + 6); c.stroke();

    var g = top.getContext("2d");
    ground(g, top.height - 22, "top view, x forward, y left; red: contacts, dashed: support polygon, black: centre of mass");
    f.top.forEach(function (p, k) {
      polygon(g, p, dx, sx, sy); g.fillStyle = FILL[data.sides[k]]; g.fill();
      g.strokeStyle = "#223"; g.lineWidth = 0.8; g.stroke();
    });
    if (f.support.length >= 4) {
      g.setLineDash([6, 4]); g.strokeStyle = "#d62728"; g.lineWidth = 1.5;
      polygon(g, f.support, dx, sx, sy); g.stroke(); g.setLineDash([]);
    }
    f.contacts.forEach(function (p) {
      g.fillStyle = "#d62728"; g.beginPath(); g.arc(sx(p[0] + dx), sy(p[1]), 5, 0, 2 * Math.PI); g.fill();
    });
    g.fillStyle = "#000"; g.beginPath(); g.arc(sx(f.com[0] + dx), sy(f.com[1]), 5, 0, 2 * Math.PI); g.fill();

    clock.textContent = "t = " + t.toFixed(2) + " s (cycle " + (at.cycle + 1) + " of " + N + ", frame " + at.index + ")";
    segment.textContent = "segment: " + data.segments[f.s];
    slider.value = t;
  }

  var now = 0, playing = false, last = null;
  function tick(stamp) {
    if (!playing) { return; }
    if (last !== null) { now = (now + (stamp - last) / 1000) % total; }
    last = stamp; draw(now); requestAnimationFrame(tick);
  }
  function setPlaying(p) {
    playing = p; last = null; button.textContent = p ? "Pause" : "Play";
    if (p) { requestAnimationFrame(tick); }
  }
  button.addEventListener("click", function () { setPlaying(!playing); });
  slider.max = total; slider.step = 0.001;
  slider.addEventListener("input", function () { setPlaying(false); now = Number(slider.value); draw(now); });

  // #t=1.23 shows that time (a failed check's link); #view=ID shows the section ID alone
  // (#view=animation&t=1.23: the animation at that time, as the browser test screenshots it).
  function fromHash() {
    var params = {};
    location.hash.replace(/^#/, "").split("&").forEach(function (kv) {
      var p = kv.split("="); if (p[0]) { params[p[0]] = p[1]; }
    });
    var shown = params.view && document.getElementById(params.view);
    if (shown && shown.parentNode === body) { body.classList.add("only-view"); shown.classList.add("shown"); }
    if (params.t !== undefined && isFinite(Number(params.t))) {
      setPlaying(false); now = Math.min(total, Math.max(0, Number(params.t))); draw(now);
      if (params.view !== "animation") { document.getElementById("animation").scrollIntoView(); }
      return true;
    }
    return false;
  }
  // Self-check, before a #view hides the plots: every plot drew something. The browser test
  // reads these attributes.
  var figures = document.querySelectorAll("figure.plot"), empty = [];
  figures.forEach(function (fig) {
    var svg = fig.querySelector("svg");
    // Data, not axes: a line of three points or more (axes and ticks have two), a heat map's
    // cells or marked points; and the drawing laid out with a size.
    var lines = svg ? Array.prototype.filter.call(svg.querySelectorAll("polyline"), function (p) {
      return p.points.numberOfItems >= 3;
    }).length : 0;
    var cells = svg ? svg.querySelectorAll("rect").length : 0;
    // Marked points (a line of one or two points is drawn with its points marked).
    var marks = svg ? svg.querySelectorAll("circle").length : 0;
    var bb = svg ? svg.getBBox() : { width: 0, height: 0 };
    if ((lines === 0 && cells < 20 && marks === 0) || !(bb.width > 0 && bb.height > 0)) { empty.push(fig.id); }
  });
  body.dataset.plots = String(figures.length);
  body.dataset.emptyPlots = empty.join(" ");
  body.dataset.frames = String(frames.length);
  body.dataset.ready = "yes";
  if (empty.length > 0) { console.error("crawlgait report: plots without content: " + empty.join(" ")); }
  window.addEventListener("hashchange", fromHash);
  if (!fromHash()) { draw(0); }

})();
