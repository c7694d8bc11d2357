/* The overlay of plan.html (tamp_chairs.viz.plan_html, which drops this comment): the current
 * action under the legend, #t=SECONDS[&play] seeks, and document.body.dataset.tampReady /
 * tampTime for tests.  TAMP_ACTIONS ([[start s, type, label], ...]) and TAMP_COMMANDS (how many
 * scene commands the page carries) are replaced when the page is written; `viewer` is meshcat's.
 */
(function () {
  const actions = TAMP_ACTIONS;
  const expected = TAMP_COMMANDS;  // scene commands in this page; seek only after all are applied
  let handled = 0;
  const handle = viewer.handle_command_bytearray.bind(viewer);
  viewer.handle_command_bytearray = function (bytes) {
    try { handle(bytes); } finally { handled += 1; }
  };
  const now = document.getElementById("tamp-now");
  function label(t) {
    let text = "";
    for (const a of actions) { if (a[0] <= t + 1e-6) text = a[2]; else break; }
    return "t = " + t.toFixed(1) + " s  " + text;
  }
  function tick() {
    now.textContent = label(viewer.animator.time || 0);
    requestAnimationFrame(tick);
  }
  function afterTwoFrames(f) { requestAnimationFrame(() => requestAnimationFrame(f)); }
  // #t=SECONDS: pause there; #t=SECONDS&play: play from there (also when the fragment changes)
  function seekFromHash() {
    const params = new URLSearchParams(location.hash.slice(1));
    if (!params.has("t")) return;
    const t = parseFloat(params.get("t"));
    if (!isFinite(t)) return;
    const anim = viewer.animator;
    const clamped = Math.max(0, Math.min(anim.duration, t));
    anim.pause();
    anim.seek(clamped);
    anim.display_progress(clamped);
    if (params.has("play")) anim.play();
    now.textContent = label(clamped);
    afterTwoFrames(() => { document.body.dataset.tampTime = String(clamped); });
  }
  function ready() {
    const anim = (typeof viewer !== "undefined") ? viewer.animator : null;
    if (!anim || anim.actions.length === 0 || handled < expected) {
      setTimeout(ready, 20);
      return;
    }
    seekFromHash();
    window.addEventListener("hashchange", seekFromHash);
    afterTwoFrames(() => { document.body.dataset.tampReady = "1"; });
    tick();
  }
  ready();
})();
