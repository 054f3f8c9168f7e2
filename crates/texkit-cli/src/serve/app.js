// texkit playground: asks the server for renders by query string and
// shows them; keeps the camera, previews at a quarter size while dragging.
"use strict";
const $ = (id) => document.getElementById(id);
const client = Math.random().toString(36).slice(2, 12);
let seq = 0;
const cam = { yaw: 0, pitch: 0, zoom: 1, pan_x: 0, pan_y: 0 };
let split = 50;
let idle = null;

// The server's limits; a value outside them is clamped, and the note
// under the image says so.
const LIMITS = { width: [16, 1024], spp: [1, 4], max_aniso: [1, 64] };

function clamped(id, v, notes) {
  const [lo, hi] = LIMITS[id];
  const c = Math.max(lo, Math.min(hi, v));
  if (c !== v) notes.push(id.replace("_", " ") + " " + v + " is outside " + lo + " to " + hi + ": rendered with " + c);
  return c;
}

// Pixels to render: the Width field, or (empty) the view's size on this
// screen in device pixels, so the image is shown at the size it has.
function targetWidth(notes) {
  const typed = parseInt($("width").value, 10);
  if (!Number.isNaN(typed)) return clamped("width", typed, notes);
  // As wide as the view area, and short enough to stay in the window
  // (on narrow screens the image sits above the controls: a smaller share).
  const share = window.innerWidth <= 900 ? 0.55 : 0.85;
  const css = Math.min($("view-area").clientWidth || 480, Math.round(window.innerHeight * share));
  return Math.max(16, Math.min(1024, Math.round(css * (window.devicePixelRatio || 1))));
}

function params(side, preview) {
  const p = new URLSearchParams();
  const notes = [];
  p.set("scene", $("scene").value);
  const w = targetWidth(notes);
  p.set("width", String(preview ? Math.max(16, Math.round(w / 4)) : w));
  const spp = parseInt($("spp").value, 10);
  p.set("spp", preview ? "1" : String(Number.isNaN(spp) ? 1 : clamped("spp", spp, notes)));
  for (const id of ["interp", "derivatives", "filter", "lod", "detail", "mip_filter", "envmap"]) {
    let v = $(id).value;
    if (side === "b" && (id === "filter" || id === "detail") && $(id + "_b").value) v = $(id + "_b").value;
    if (v) p.set(id, v);
  }
  for (const id of ["max_aniso", "height_scale", "linear", "binary", "ring_width", "frequency", "turbulence", "density", "opacity", "gloss", "reflectivity", "alpha_cutoff"]) {
    if ($(id).value === "") continue;
    p.set(id, id in LIMITS ? String(clamped(id, Number($(id).value), notes)) : $(id).value);
  }
  if ($("light_on").checked) {
    p.set("light_azimuth", $("light_azimuth").value);
    p.set("light_elevation", $("light_elevation").value);
  }
  for (const k of Object.keys(cam)) p.set(k, cam[k].toFixed(4));
  p.set("client", client + side);
  if (side === "a" && !preview) {
    $("note").hidden = notes.length === 0;
    $("note").textContent = notes.join("; ");
  }
  return p;
}

// What each half of the split view shows.
function labels() {
  const on = $("split").checked;
  const name = (id, side) => {
    const v = side === "b" && $(id + "_b").value ? $(id + "_b").value : $(id).value;
    return v || sceneValues[id] || "scene's " + (id === "filter" ? "filter" : "technique");
  };
  for (const side of ["a", "b"]) {
    const l = $("label-" + side);
    l.hidden = !on;
    l.textContent = (side === "a" ? "left: " : "right: ") + name("filter", side) + ", " + name("detail", side);
  }
}

async function fetchInto(img, side, preview) {
  const p = params(side, preview);
  const mine = String(++seq);
  p.set("seq", mine);
  // The newest request owns the image: an older response that arrives
  // later (its render had started before the newer one was asked for)
  // must not replace it.
  img.dataset.want = mine;
  const stale = () => img.dataset.want !== mine;
  img.dataset.state = "loading";
  const r = await fetch("/api/render?" + p.toString());
  if (r.status === 409 || stale()) return null; // replaced by a newer request
  if (!r.ok) {
    $("status").textContent = "Error " + r.status + ": " + (await r.text());
    img.dataset.state = "error";
    return null;
  }
  const blob = await r.blob();
  if (stale()) return null;
  const url = URL.createObjectURL(blob);
  await new Promise((done) => { img.onload = done; img.src = url; });
  URL.revokeObjectURL(url);
  if (stale()) return null;
  // CSS pixels = device pixels / ratio: shown at the size it was rendered for.
  if (!preview && img.id === "image-a") img.style.width = img.naturalWidth / (window.devicePixelRatio || 1) + "px";
  img.dataset.state = preview ? "preview" : "ready";
  img.dataset.seq = p.get("seq");
  return r.headers.get("X-Render-Ms");
}

async function update(preview) {
  const a = $("image-a"), b = $("image-b");
  const splitOn = $("split").checked;
  b.hidden = !splitOn;
  $("divider").hidden = !splitOn;
  labels();
  const jobs = [fetchInto(a, "a", preview)];
  if (splitOn) jobs.push(fetchInto(b, "b", preview));
  const [ms, msb] = await Promise.all(jobs);
  if (ms !== null && ms !== undefined) {
    $("status").textContent = (preview ? "Preview" : "Rendered") + " in " + ms + " ms" + (msb ? " (right: " + msb + " ms)" : "");
  }
  clip();
}

function later() {
  clearTimeout(idle);
  idle = setTimeout(() => update(false), 200);
}

function moved() {
  update(true);
  later();
}

function clip() {
  $("image-b").style.clipPath = "inset(0 0 0 " + split + "%)";
  $("divider").style.left = split + "%";
  $("divider").setAttribute("aria-valuenow", String(Math.round(split)));
}

function setup() {
  const view = $("view");
  let drag = null;
  view.addEventListener("pointerdown", (e) => {
    if (e.target === $("divider")) return;
    drag = { x: e.clientX, y: e.clientY, pan: e.shiftKey };
    view.setPointerCapture(e.pointerId);
  });
  view.addEventListener("pointermove", (e) => {
    if (!drag) return;
    const dx = e.clientX - drag.x, dy = e.clientY - drag.y;
    drag.x = e.clientX; drag.y = e.clientY;
    if (drag.pan) { cam.pan_x -= dx * 0.002; cam.pan_y += dy * 0.002; }
    else { cam.yaw -= dx * 0.4; cam.pitch = Math.max(-85, Math.min(85, cam.pitch + dy * 0.3)); }
    moved();
  });
  view.addEventListener("pointerup", () => { drag = null; });
  view.addEventListener("wheel", (e) => {
    e.preventDefault();
    cam.zoom = Math.max(0.05, Math.min(20, cam.zoom * Math.exp(e.deltaY * 0.001)));
    moved();
  }, { passive: false });
  view.addEventListener("keydown", (e) => {
    const keys = {
      ArrowLeft: () => (cam.yaw += 5), ArrowRight: () => (cam.yaw -= 5),
      ArrowUp: () => (cam.pitch = Math.min(85, cam.pitch + 5)), ArrowDown: () => (cam.pitch = Math.max(-85, cam.pitch - 5)),
      "+": () => (cam.zoom = Math.max(0.05, cam.zoom / 1.1)), "-": () => (cam.zoom = Math.min(20, cam.zoom * 1.1)),
      w: () => (cam.pan_y += 0.02), s: () => (cam.pan_y -= 0.02), a: () => (cam.pan_x -= 0.02), d: () => (cam.pan_x += 0.02),
    };
    if (keys[e.key]) { e.preventDefault(); keys[e.key](); moved(); }
  });
  const divider = $("divider");
  let dividing = false;
  divider.addEventListener("pointerdown", (e) => { dividing = true; divider.setPointerCapture(e.pointerId); e.stopPropagation(); });
  divider.addEventListener("pointermove", (e) => {
    if (!dividing) return;
    const r = view.getBoundingClientRect();
    split = Math.max(0, Math.min(100, ((e.clientX - r.left) / r.width) * 100));
    clip();
  });
  divider.addEventListener("pointerup", () => { dividing = false; });
  divider.addEventListener("keydown", (e) => {
    if (e.key === "ArrowLeft") split = Math.max(0, split - 5);
    else if (e.key === "ArrowRight") split = Math.min(100, split + 5);
    else return;
    e.preventDefault();
    clip();
  });
  for (const el of document.querySelectorAll("#controls select, #controls input")) {
    // A new scene first brings its own settings (see sceneSettings).
    if (el.id === "scene") continue;
    el.addEventListener("change", () => update(false));
  }
  $("reset").addEventListener("click", () => { Object.assign(cam, { yaw: 0, pitch: 0, zoom: 1, pan_x: 0, pan_y: 0 }); update(false); });
  $("measure").addEventListener("click", async () => {
    $("status").textContent = "Rendering the reference…";
    const r = await fetch("/api/error?" + params("a", false).toString());
    const t = await r.text();
    if (!r.ok) { $("status").textContent = "Error " + r.status + ": " + t; return; }
    const j = JSON.parse(t);
    $("status").textContent = "RMSE " + j.rmse.toFixed(4) + (j.psnr === null ? "" : ", PSNR " + j.psnr.toFixed(2) + " dB") + " against a 4 x 4-supersampled reference";
  });
}

// The scene's own values, shown where a control is left to the scene: as
// the placeholder of an empty number field, in the "scene's" option of a
// list, and as the light sliders' position while the light is not
// overridden. The scale fields (opacity, gloss, reflectivity) are 1.
const SCALES = ["opacity", "gloss", "reflectivity"];
let sceneValues = {};

async function sceneSettings() {
  const r = await fetch("/api/scene?scene=" + encodeURIComponent($("scene").value));
  if (!r.ok) return;
  const v = await r.json();
  sceneValues = v;
  for (const el of document.querySelectorAll("#controls input[type=number][placeholder]")) {
    if (SCALES.includes(el.id)) el.placeholder = "1 (scene's)";
    else if (el.id in v) el.placeholder = v[el.id] === null ? "not in this scene" : v[el.id] + " (scene's)";
  }
  for (const sel of document.querySelectorAll("#controls select")) {
    const o = sel.querySelector('option[value=""]');
    if (o && sel.id in v) o.textContent = v[sel.id] === null ? "scene's (none)" : "scene's (" + v[sel.id] + ")";
  }
  if (v.max_aniso !== null) $("max_aniso").value = v.max_aniso;
  if (!$("light_on").checked) {
    for (const id of ["light_azimuth", "light_elevation"]) if (v[id] !== null) $(id).value = v[id];
  }
}

async function main() {
  setup();
  const r = await fetch("/api/scenes");
  const names = await r.json();
  const sel = $("scene");
  for (const n of names) {
    const o = document.createElement("option");
    o.textContent = n;
    sel.appendChild(o);
  }
  sel.addEventListener("change", async () => { await sceneSettings(); update(false); });
  await sceneSettings();
  await update(false);
}

main();
