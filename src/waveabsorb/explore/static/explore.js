// waveabsorb explore: the page sends its settings, the library computes, Plotly draws.
// Only the latest request matters: each new one aborts the one in flight.
"use strict";

const FIELDS = ["law", "cutoff_rad_s", "modes", "ts_s", "delay_s", "approximation", "order",
  "band_low_rad_s", "band_high_rad_s", "plant_discretization", "disturbance_hz",
  "min_mode1_damping", "min_gain_margin_db"];
const RED = "#c62828", GREEN = "#2e7d32", GREY = "#9e9e9e", BLUE = "#1565c0";
let inFlight = null;
let lastDocument = null;

function fmt(x) {  // four significant digits: the page and the tests read the same text
  return x === null ? "—" : Number(x).toPrecision(4);
}

function gain() {
  return Math.pow(10, Number(document.getElementById("gain-slider").value));
}

function query() {
  const params = new URLSearchParams();
  params.set("gain", String(gain()));
  for (const name of FIELDS) {
    const value = document.getElementById(name).value.trim();
    if (value !== "") params.set(name, value);
  }
  return params.toString();
}

function layout(title, xtitle, ytitle, extra) {
  return Object.assign({
    title: { text: title, font: { size: 14 } },
    margin: { l: 60, r: 10, t: 36, b: 44 },
    xaxis: { title: { text: xtitle } }, yaxis: { title: { text: ytitle } },
    legend: { font: { size: 10 } }, uirevision: title,
  }, extra || {});
}

function drawBode(doc) {
  const b = doc.bode, closedName = doc.stable ? "closed loop" : "closed loop (UNSTABLE)";
  const color = doc.stable ? BLUE : RED;
  const traces = [
    { x: b.omega_rad_s, y: b.open.magnitude_db, name: "open loop", line: { color: GREY } },
    { x: b.omega_rad_s, y: b.closed.magnitude_db, name: closedName, line: { color: color } },
    { x: b.omega_rad_s, y: b.open.phase_deg, name: "open, phase", yaxis: "y2",
      line: { color: GREY, dash: "dot" }, showlegend: false },
    { x: b.omega_rad_s, y: b.closed.phase_deg, name: "closed, phase", yaxis: "y2",
      line: { color: color, dash: "dot" }, showlegend: false },
  ];
  Plotly.react("bode", traces, layout("Bode θ/M (solid: magnitude, dotted: phase)",
    "ω (rad/s)", "magnitude (dB)", {
      xaxis: { type: "log", title: { text: "ω (rad/s)" } },
      yaxis2: { title: { text: "phase (deg)" }, overlaying: "y", side: "right" },
      shapes: [{ type: "line", x0: b.nyquist_rad_s, x1: b.nyquist_rad_s, yref: "paper",
                 y0: 0, y1: 1, line: { dash: "dash", color: "#555" } }],
    }));
}

function drawZPlane(doc) {
  const t = [];
  for (let k = 0; k <= 200; k++) t.push(2 * Math.PI * k / 200);
  const inside = doc.poles_z.real.map((x, i) => Math.hypot(x, doc.poles_z.imag[i]) < 1);
  const folded = doc.folded_modes.map((m) => m - 1);
  const traces = [
    { x: t.map(Math.cos), y: t.map(Math.sin), name: "unit circle", mode: "lines",
      line: { color: "#555" } },
    { x: doc.open_poles_z.real, y: doc.open_poles_z.imag, name: "open-loop poles",
      mode: "markers", marker: { symbol: "x", color: GREY, size: 8 } },
    { x: folded.map((k) => doc.open_poles_z.real[k]), y: folded.map((k) => doc.open_poles_z.imag[k]),
      text: doc.folded_modes.map((m) => "mode " + m + " (folded)"),
      name: "modes above Nyquist (folded)", mode: "markers",
      marker: { symbol: "circle-open", color: "#ef6c00", size: 12 } },
    { x: doc.poles_z.real.filter((_, i) => inside[i]), y: doc.poles_z.imag.filter((_, i) => inside[i]),
      name: "closed-loop poles", mode: "markers", marker: { color: BLUE, size: 7 } },
    { x: doc.poles_z.real.filter((_, i) => !inside[i]), y: doc.poles_z.imag.filter((_, i) => !inside[i]),
      name: "unstable poles", mode: "markers", marker: { color: RED, size: 10 } },
  ];
  Plotly.react("zplane", traces, layout("z-plane poles", "Re z", "Im z", {
    yaxis: { title: { text: "Im z" }, scaleanchor: "x" },
  }));
}

function drawDamping(doc) {
  const modes = doc.modes.map((m) => m.mode);
  const closed = doc.modes.map((m) => m.damping_ratio);
  const need = doc.requirements.min_mode1_damping;
  Plotly.react("damping", [
    { type: "bar", x: modes, y: doc.modes.map((m) => m.open_loop_damping_ratio), name: "open loop",
      marker: { color: GREY } },
    { type: "bar", x: modes, y: closed, name: "closed loop",
      marker: { color: closed.map((z) => (z !== null && z > 0 ? BLUE : RED)) } },
  ], layout("Damping ratio per mode (red: unstable)", "mode", "damping ratio ζ", {
    barmode: "group", xaxis: { title: { text: "mode" }, dtick: 1 },
    shapes: need > 0 ? [{ type: "rect", xref: "x", x0: doc.first_elastic_mode - 0.5,
      x1: doc.first_elastic_mode + 0.5, y0: 0, y1: need,
      fillcolor: RED, opacity: 0.15, line: { width: 0 } }] : [],
  }));
}

function drawTradeOff(doc) {
  const t = doc.trade_off, g = doc.settings.gain, req = doc.requirements;
  const shapes = [];
  if (req.min_mode1_damping > 0) {
    shapes.push({ type: "rect", xref: "paper", x0: 0, x1: 1, y0: Math.min(0, ...t.mode1_damping.filter((v) => v !== null)),
      y1: req.min_mode1_damping, fillcolor: RED, opacity: 0.12, line: { width: 0 } });
  }
  // Gains within the required margin of the stability limit violate the margin.
  const limit = t.max_stable_gain / Math.pow(10, req.min_gain_margin_db / 20);
  if (!t.all_stable) {
    shapes.push({ type: "rect", yref: "paper", x0: limit, x1: t.gains[t.gains.length - 1],
      y0: 0, y1: 1, fillcolor: "#ef6c00", opacity: 0.12, line: { width: 0 } });
  }
  const current = doc.requirements.mode1_damping;
  Plotly.react("tradeoff", [
    { x: t.gains, y: t.mode1_damping, name: "mode-1 damping", line: { color: BLUE } },
    { x: t.gains.filter((_, i) => !t.stable[i]), y: t.mode1_damping.filter((_, i) => !t.stable[i]),
      name: "unstable gains", mode: "markers", marker: { color: RED, symbol: "circle-open" } },
    { x: [g], y: [current], name: "current gain " + fmt(g), mode: "markers",
      marker: { color: doc.stable ? GREEN : RED, size: 12, symbol: "diamond" } },
  ], layout("Gain trade-off (shaded: requirements violated)", "gain factor",
    "mode-1 damping ratio", { shapes: shapes }));
}

function drawForced(doc) {
  const f = doc.forced;
  const name = doc.stable ? "closed loop" : "closed loop — UNSTABLE (" + doc.unstable.join(", ") + ")";
  Plotly.react("forced", [
    { x: f.time_s, y: f.theta_open_rad, name: "open loop", line: { color: GREY, width: 1 } },
    { x: f.time_s, y: f.theta_closed_rad, name: name,
      line: { color: doc.stable ? BLUE : RED, width: 1 } },
  ], layout("Response θ to 0.05 sin(2π·" + doc.settings.disturbance_hz + "t) N·m", "time (s)",
    "θ (rad)"));
}

function drawTable(doc) {
  const body = document.querySelector("#damping-table tbody");
  body.innerHTML = "";
  for (const m of doc.modes) {
    const row = document.createElement("tr");
    row.dataset.mode = m.mode;
    if (m.damping_ratio === null || m.damping_ratio <= 0 || doc.unstable.includes("mode " + m.mode)) {
      row.className = "unstable";
    }
    for (const [key, value] of [["mode", m.mode], ["open_loop_frequency_hz", fmt(m.open_loop_frequency_hz)],
      ["open_loop_damping_ratio", fmt(m.open_loop_damping_ratio)], ["frequency_hz", fmt(m.frequency_hz)],
      ["damping_ratio", fmt(m.damping_ratio)]]) {
      const cell = document.createElement("td");
      cell.className = key;
      cell.textContent = value;
      row.appendChild(cell);
    }
    body.appendChild(row);
  }
}

function verdict(ok, element, text) {
  element.textContent = (ok ? "met: " : "violated: ") + text;
  element.className = ok ? "met" : "violated";
}

function draw(doc) {
  lastDocument = doc;
  const v = document.getElementById("verdict");
  v.textContent = doc.stable ? "STABLE" : "UNSTABLE: " + doc.unstable.join(", ");
  v.className = doc.stable ? "stable" : "unstable";
  document.getElementById("margins").textContent = "gain margin " + fmt(doc.gain_margin_db) +
    " dB, phase margin " + fmt(doc.phase_margin_deg) + " deg, max stable gain " +
    fmt(doc.trade_off.max_stable_gain);
  const r = doc.requirements;
  const unstable = "the loop is unstable (" + doc.unstable.join(", ") + ")";
  verdict(r.damping_met, document.getElementById("damping-requirement"), doc.stable
    ? "ζ1 = " + fmt(r.mode1_damping) + (r.damping_met ? " ≥ " : " < ") + r.min_mode1_damping
    : unstable);
  verdict(r.margin_met, document.getElementById("margin-requirement"), doc.stable
    ? "GM = " + fmt(doc.gain_margin_db) + (r.margin_met ? " dB ≥ " : " dB < ") +
      r.min_gain_margin_db + " dB"
    : unstable);
  drawTable(doc); drawBode(doc); drawZPlane(doc); drawDamping(doc); drawTradeOff(doc);
  drawForced(doc);
  document.body.dataset.settled = query();
}

async function update() {
  document.getElementById("gain-value").textContent = fmt(gain());
  if (inFlight) inFlight.abort();
  const controller = new AbortController();
  inFlight = controller;
  const asked = query();
  document.body.dataset.settled = "";
  document.getElementById("busy").textContent = "computing…";
  try {
    const response = await fetch("/api/update?" + asked, { signal: controller.signal });
    const doc = await response.json();
    if (controller !== inFlight) return;
    if (response.status === 409) return;  // a newer request of ours is queued
    if (!response.ok) {
      document.getElementById("error").textContent = doc.error;
      const v = document.getElementById("verdict");
      v.textContent = "settings refused (plots show the last valid design)";
      v.className = "";
      document.body.dataset.settled = asked;
    } else {
      document.getElementById("error").textContent = "";
      draw(doc);
    }
  } catch (err) {
    if (err.name !== "AbortError") document.getElementById("error").textContent = String(err);
  } finally {
    if (controller === inFlight) {
      document.getElementById("busy").textContent = "";
      inFlight = null;
    }
  }
}

function download(path) {
  window.location.href = path + "?" + query();
}

// The export answers with the nominal loop's verdict (X-Waveabsorb-Loop-Stable): the file
// is saved either way (the user asked for it), and an unstable loop is said so on the page.
async function exportController() {
  const status = document.getElementById("export-status");
  status.textContent = "exporting…";
  status.className = "";
  status.dataset.stable = "";
  try {
    const response = await fetch("/api/export?" + query());
    if (!response.ok) {
      status.textContent = "export refused: " + (await response.json()).error;
      status.className = "violated";
      return;
    }
    const stable = response.headers.get("X-Waveabsorb-Loop-Stable") === "true";
    const stored = response.headers.get("X-Waveabsorb-Loop-Stable-Stored") === "true";
    const match = /filename="([^"]+)"/.exec(response.headers.get("Content-Disposition") || "");
    const name = match ? match[1] : "controller.json";
    const link = document.createElement("a");
    link.href = URL.createObjectURL(await response.blob());
    link.download = name;
    document.body.appendChild(link);
    link.click();
    link.remove();
    setTimeout(() => URL.revokeObjectURL(link.href), 60000);
    if (!stable) {
      status.textContent = "WARNING: exported " + name + " for an UNSTABLE loop: the nominal " +
        "closed loop with this controller is unstable. Do not run it on the structure.";
      status.className = "unstable-export";
    } else if (!stored) {
      status.textContent = "WARNING: exported " + name + ": the loop is stable as designed " +
        "but UNSTABLE with the coefficients as stored.";
      status.className = "unstable-export";
    } else {
      status.textContent = "exported " + name + " (stable loop)";
      status.className = "met";
    }
    status.dataset.stable = String(stable);
  } catch (err) {
    status.textContent = "export failed: " + String(err);
    status.className = "violated";
  }
}

document.getElementById("gain-slider").addEventListener("input", update);
for (const name of FIELDS) document.getElementById(name).addEventListener("change", update);
document.getElementById("export").addEventListener("click", exportController);
document.getElementById("report").addEventListener("click", () => download("/api/report"));
update();
