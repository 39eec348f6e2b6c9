// The companion end to end, in a real browser (Debian's chromium, headless, driven by
// playwright-core; nothing is downloaded). Real parts: the daemon (proxbase_daemon over the
// in-process CAN bus with the simulated drives: tests/companion/inproc_daemon), Cyclone DDS
// with DDS Security (a throw-away PKI made by `proxbase security`), proxbase-companion, the app,
// SQLite. The browser runs on the host (in the UML guest one page load takes minutes).
//
//   1. pairing: an unpaired browser sees the read-only view with Stop; the one-time code pairs it;
//   2. a 3-trial session in each condition: Stop tapped mid-approach, every question answered;
//   3. the SUS filled and scored; the comfort picture;
//   4. the store holds the trials (conditions, person stops, distances, answers) and the SUS
//      score; the daemon's DDS output (its StopEvents, read back over DDS by inproc_daemon) has
//      a user stop for each physical tap, at the stored distance and the commanded bearing, after
//      which the simulated base did not move; an unpaired browser saw none of the session and
//      was refused when it tried to start one;
//   5. the page closed mid-approach, and a page that stays open but goes quiet: the base halts
//      (fail-safe link) and the app says why;
//   6. camera AR (WebXR immersive-ar) in the virtual condition: Debian's chromium has no AR
//      device, so the app must not offer it there; a second tablet runs the session under IWER
//      (Meta's WebXR emulation runtime, from npm) with chromium's real WebGL, and the robot
//      must be drawn where the approach puts it;
//   7. axe-core: no violation on any screen. Screenshots of each screen (see `shots`).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { spawn, execFileSync } from 'node:child_process';
import { mkdtempSync, mkdirSync, readFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, dirname } from 'node:path';
import { fileURLToPath } from 'node:url';
import { createRequire } from 'node:module';
import { chromium } from 'playwright-core';

const require = createRequire(import.meta.url);
const here = dirname(fileURLToPath(import.meta.url));
const source = process.env.PROXBASE_SOURCE_DIR || join(here, '..', '..');
const build = process.env.PROXBASE_BUILD_DIR || join(source, 'build');
// The screenshots land in the build tree; PROXBASE_SCREENSHOT_DIR=docs/companion refreshes the
// committed ones (a test run does not touch the source tree).
const shots = process.env.PROXBASE_SCREENSHOT_DIR || join(build, 'companion_screenshots');
const chromiumPath = process.env.CHROMIUM || '/usr/bin/chromium';
const axeSource = readFileSync(require.resolve('axe-core/axe.min.js'), 'utf8');
const iwerSource = readFileSync(require.resolve('iwer/build/iwer.min.js'), 'utf8');

// An AR tablet for IWER: one camera view (no stereo), screen-space taps, held at a seated
// person's eye height. Its camera looks along -z at the start; `turnTablet(yaw, pitch)` turns it
// by yaw degrees to the left and pitch degrees up, as a person turns it to look at the robot.
const TABLET_EYE_M = 1.1;
const TABLET_FOVY = Math.PI / 2;  // IWER's default vertical field of view
const arTablet = `${iwerSource}
  window.arTablet = new IWER.XRDevice({ name: 'AR tablet', controllerConfig: undefined,
    supportedSessionModes: ['inline', 'immersive-ar'], supportedFeatures: ['viewer', 'local', 'local-floor', 'dom-overlay'],
    supportedFrameRates: [60], isSystemKeyboardSupported: false, internalNominalFrameRate: 60,
    environmentBlendModes: { 'immersive-ar': 'alpha-blend' }, interactionMode: 'screen-space',
    userAgent: navigator.userAgent }, { stereoEnabled: false, fovy: ${TABLET_FOVY} });
  window.arTablet.position.y = ${TABLET_EYE_M};
  window.arTablet.installRuntime({ forceInstall: true });
  // The time between the page's messages (pings every 250 ms), to explain a fail-safe stop.
  window.sendGaps = [];
  { let last = 0; const send = WebSocket.prototype.send;
    WebSocket.prototype.send = function (d) {
      const n = performance.now();
      if (last) window.sendGaps.push([Math.round(n - last), String(d).slice(0, 30)]);
      last = n;
      return send.call(this, d);
    }; }
  window.turnTablet = (yaw, pitch) => {
    const y = yaw * Math.PI / 360, p = pitch * Math.PI / 360;  // half angles
    const ay = Math.sin(y), aw = Math.cos(y), bx = Math.sin(p), bw = Math.cos(p);
    window.arTablet.quaternion.set(aw * bx, bw * ay, -ay * bx, aw * bw);  // yaw, then pitch
  };`;

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
// PROXBASE_E2E_ECHO=1 echoes the daemon's and companion's output as the test runs.
const echo = Boolean(process.env.PROXBASE_E2E_ECHO);

function start(name, exe, args, log) {
  const child = spawn(exe, args, { stdio: ['ignore', 'pipe', 'pipe'] });
  child.output = '';
  for (const s of [child.stdout, child.stderr]) {
    s.on('data', (d) => { child.output += d.toString(); if (log) process.stderr.write(`[${name}] ${d}`); });
  }
  return child;
}

async function waitFor(predicate, timeoutMs, what) {
  const end = Date.now() + timeoutMs;
  while (Date.now() < end) {
    const v = predicate();
    if (v) return v;
    await sleep(50);
  }
  throw new Error(`timed out waiting for ${what}`);
}

function sql(db, query) {
  return execFileSync('sqlite3', ['-json', db, query], { encoding: 'utf8' }).trim() || '[]';
}

async function tap(page, selector) {
  // A finger on the screen (a touch through the browser's input pipeline, hit-tested: it lands
  // on whatever is on top there), whose pointerdown is what the app acts on.
  await page.locator(selector).tap();
}

// Under IWER the emulated XR canvas lies over the page (on a real AR tablet the DOM overlay is
// on top), so a hit-tested tap would land on the canvas: the AR tablet's taps go to the element.
async function arTap(page, selector) {
  await page.locator(selector).dispatchEvent('pointerdown', { pointerType: 'touch', isPrimary: true });
}

async function axe(page, screen, violations) {
  await page.evaluate(axeSource);
  const result = await page.evaluate(async () => {
    // eslint-disable-next-line no-undef
    const r = await axe.run(document, { runOnly: { type: 'tag', values: ['wcag2a', 'wcag2aa', 'wcag21a', 'wcag21aa', 'wcag22aa'] } });
    return r.violations.map((v) => `${v.id}: ${v.help} (${v.nodes.map((n) => n.target.join(' ')).join(', ')})`);
  });
  if (result.length) violations.push(`${screen}: ${result.join('; ')}`);
}

async function shot(page, name) {
  mkdirSync(shots, { recursive: true });
  await page.screenshot({ path: join(shots, `${name}.png`), fullPage: false });
}

// The daemon's StopEvents as inproc_daemon read them over DDS.
function ddsStopEvents(daemon) {
  return [...daemon.output.matchAll(/^dds StopEvent (\{.*\})$/gm)].map((m) => JSON.parse(m[1]));
}

const QUESTIONS = JSON.parse(readFileSync(join(source, 'data', 'questions.json'), 'utf8')).questions;

// Sizes on the current screen: Stop against every other visible thing a person sees or touches
// (buttons, fields, options, the map and the comfort picture).
async function stopIsLargest(page, label) {
  const s = await page.evaluate(() => {
    const box = (el) => el.getBoundingClientRect();
    const area = (el) => box(el).width * box(el).height;
    const visible = (el) => el.id !== 'stop' && box(el).width > 0 && el.closest('[hidden]') === null;
    const others = [...document.querySelectorAll('button, input, label.option, svg')].filter(visible);
    const targets = others.filter((e) => e.tagName !== 'svg' && e.type !== 'radio');
    const largest = others.reduce((a, e) => (area(e) > area(a) ? e : a), others[0]);
    return { stop: area(document.getElementById('stop')), maxOther: area(largest), largest: largest.id || largest.tagName,
             minSide: Math.min(...targets.map((e) => Math.min(box(e).width, box(e).height))) };
  });
  assert.ok(s.stop > s.maxOther, `${label}: Stop ${s.stop} px² is not the largest (${s.largest}: ${s.maxOther})`);
  // 2 cm at CSS's 96 px per inch is 75.6 px.
  assert.ok(s.minSide >= 75.6, `${label}: a touch target is ${s.minSide} px (< 2 cm)`);
}

async function runTrials(page, count, condition, violations) {
  const asked = [];
  for (let k = 1; k <= count; ++k) {
    await page.locator('#activity-progress', { hasText: `Trial ${k} of ${count}` }).waitFor({ timeout: 60000 });
    if (condition === 'virtual') {
      // The study's activity: the object lies in the room, the robot fetches it, then comes.
      await page.locator('#activity-text', { hasText: 'fetch the' }).waitFor({ timeout: 15000 });
      if (k === 1) await shot(page, 'activity_virtual_fetch');
      await page.locator('#activity-text', { hasText: 'Here it comes' }).waitFor({ timeout: 20000 });
    }
    // Let the robot come closer, then press Stop.
    if (condition === 'physical') {
      // The map shows the base live where the daemon reports it (BaseState), coming closer.
      const where = () => page.evaluate(() => {
        const s = state.lastState, r = document.getElementById('map-robot');
        return { cx: Number(r.getAttribute('cx')), cy: Number(r.getAttribute('cy')),
                 ex: s.base.x - s.person.x, ey: -(s.base.y - s.person.y), d: s.base.person_distance };
      });
      await sleep(1000);
      const a = await where();
      await sleep(1000);
      const b = await where();
      assert.ok(Math.hypot(b.cx - a.cx, b.cy - a.cy) > 0.1 && b.d < a.d, `trial ${k}: the base does not move on the map: ${JSON.stringify([a, b])}`);
      assert.ok(Math.hypot(b.cx - b.ex, b.cy - b.ey) < 0.01, `trial ${k}: the map is not where BaseState puts the base: ${JSON.stringify(b)}`);
      await sleep(500);
    } else {
      await sleep(1500);
    }
    // The household object the robot is bringing (the one it asks about after the stop).
    const object = (await page.locator('#activity-object-name').textContent()).trim();
    assert.ok(object.length > 0 && await page.locator('#activity-object').isVisible(), `trial ${k}: no object shown`);
    if (k === 1) await shot(page, `activity_${condition}`);
    if (k === 1 && condition === 'virtual') {
      // This browser has no AR device: no camera view is offered, the map is the view.
      assert.equal(await page.locator('#activity-ar').isVisible(), false, 'AR offered without an AR device');
      await tap(page, '#activity-view');
      assert.equal(await page.getAttribute('#activity-view', 'aria-pressed'), 'true');
      await shot(page, 'activity_virtual_chair');
    }
    await tap(page, '#stop');
    await page.locator('#screen-question').waitFor({ state: 'visible', timeout: 60000 });
    if (k === 1) {
      await shot(page, `question_${condition}`);
      await axe(page, `question_${condition}`, violations);
    }
    // The question is the one of the object the robot brought, from data/questions.json.
    const question = await page.textContent('#question-text');
    const item = QUESTIONS.find((q) => q.object === object);
    assert.ok(item, `trial ${k}: '${object}' is not one of the ${QUESTIONS.length} objects`);
    assert.equal(question, `The robot brings you the ${object}. ${item.question}`);
    assert.deepEqual([await page.textContent('#answer-0'), await page.textContent('#answer-1')], item.answers);
    asked.push({ object, answer: item.answers[0] });
    await tap(page, '#answer-0');
  }
  await page.locator('#activity-text', { hasText: 'All done' }).waitFor({ timeout: 60000 });
  return asked;
}

test('the companion app pairs, runs both conditions, records everything and halts when the tablet goes away', { timeout: 540000 }, async () => {
  const work = mkdtempSync(join(tmpdir(), 'proxbase_companion_e2e_'));
  const pki = join(work, 'pki');
  const proxbase = join(build, 'app', 'proxbase');
  execFileSync(proxbase, ['security', 'init', pki], { stdio: 'ignore' });
  // The robot of this test is the daemon, the tracker and the simulated world (which reads the
  // daemon's StopEvents back over DDS for the checks below).
  execFileSync(proxbase, ['security', 'add', 'robot', '--pki', pki, '--role', 'daemon,tracker,simulator'], { stdio: 'ignore' });
  const domain = String(150 + (process.pid % 60));
  const common = ['--set', `dds.security.pki=${pki}`, '--set', `dds.domain=${domain}`];
  const daemon = start('daemon', join(build, 'tests', 'companion', 'inproc_daemon'),
    [...common, '--set', 'dds.security.identity=robot', '--set', 'loop.fifo_priority=0',
     '--set', 'loop.lock_memory=false'], echo);
  const store = join(work, 'store.db');
  const state = join(work, 'state');
  let companion;
  let browser;
  const violations = [];
  try {
    await waitFor(() => daemon.output.includes('inproc_daemon: active') || daemon.exitCode !== null, 60000, 'the daemon');
    assert.match(daemon.output, /inproc_daemon: active/, daemon.output);
    const serve = async (port) => {
      const c = start('companion', join(build, 'app', 'proxbase-companion'),
        ['serve', ...common, '--plain-http', '--listen', '127.0.0.1', '--port', port, '--state', state,
         '--store', store, '--link-timeout', '1.0', '--set', `model.people_dir=${join(work, 'people')}`], echo);
      const serving = await waitFor(() => /serving http:\/\/127\.0\.0\.1:(\d+)\//.exec(c.output) || (c.exitCode !== null && 'dead'), 30000, 'the companion');
      assert.notEqual(serving, 'dead', c.output);
      return [c, serving[1]];
    };
    let port;
    [companion, port] = await serve('0');
    const url = `http://127.0.0.1:${port}/`;
    // Every request the app makes goes to the robot (nothing from elsewhere), under its CSP.
    const foreign = [];
    const cspErrors = [];
    const watchPage = (p) => {
      p.on('request', (r) => { if (!r.url().startsWith(url.replace(/\/$/, '')) && !r.url().startsWith('data:')) foreign.push(r.url()); });
      p.on('console', (m) => { if (/Content Security Policy|Refused to/.test(m.text())) cspErrors.push(m.text()); });
    };
    const code = /pairing code: (\d{6})/.exec(execFileSync(join(build, 'app', 'proxbase-companion'), ['pair', '--state', state], { encoding: 'utf8' }))[1];

    browser = await chromium.launch({ executablePath: chromiumPath, args: ['--no-sandbox'] });
    const context = await browser.newContext({ viewport: { width: 1024, height: 1366 }, hasTouch: true });
    context.on('page', watchPage);
    let page = await context.newPage();
    const stopsSent = [];
    page.on('websocket', (ws) => ws.on('framesent', (f) => { if (JSON.parse(f.payload).type === 'stop') stopsSent.push(Date.now()); }));
    const loadStart = Date.now();
    await page.goto(url);
    await page.locator('#screen-pair').waitFor({ state: 'visible' });
    const interactiveMs = Date.now() - loadStart;
    await page.locator('#link', { hasText: 'Connected' }).waitFor();
    await shot(page, 'pair');
    await axe(page, 'pair', violations);
    // Stop works before pairing. A shaky double touch on it counts once.
    await page.evaluate(() => {
      const stop = document.getElementById('stop');
      for (let i = 0; i < 2; ++i) stop.dispatchEvent(new PointerEvent('pointerdown', { pointerType: 'touch', isPrimary: true, bubbles: true }));
    });
    await page.locator('#link', { hasText: 'Stop sent to the robot' }).waitFor({ timeout: 10000 });
    await sleep(300);
    assert.equal(stopsSent.length, 1, 'a double touch on Stop sent it twice');
    // A wrong code is refused, the right one pairs.
    await page.fill('#pair-code', code === '000000' ? '111111' : '000000');
    await page.click('#pair-form button[type=submit]');
    await page.locator('#pair-message', { hasText: 'not valid' }).waitFor();
    await sleep(800);  // a person typing the code again (a second submit within 700 ms is a double tap)
    await page.fill('#pair-code', code);
    await page.click('#pair-form button[type=submit]');
    await page.locator('#screen-people').waitFor({ state: 'visible' });
    // The Stop taken before pairing left the base latched: the paired tablet may release it.
    await page.locator('#release').waitFor({ state: 'visible', timeout: 10000 });
    await tap(page, '#release');
    await page.locator('#link', { hasText: 'may move again' }).waitFor({ timeout: 10000 });
    await page.locator('#release').waitFor({ state: 'hidden', timeout: 10000 });

    // A second browser, not paired: the read-only view (the robot's state and Stop). It must be
    // sent nothing of the sessions below, and what it tries beyond Stop is refused.
    const watcherContext = await browser.newContext({ viewport: { width: 768, height: 1024 }, hasTouch: true, bypassCSP: true });
    const watcher = await watcherContext.newPage();
    const watcherSaw = new Set();
    watcher.on('websocket', (ws) => ws.on('framereceived', (f) => watcherSaw.add(JSON.parse(f.payload).type)));
    await watcher.goto(url);
    await watcher.locator('#screen-pair').waitFor({ state: 'visible' });
    const refused = await watcher.evaluate((u) => new Promise((resolve) => {
      const ws = new WebSocket(u.replace(/^http/, 'ws') + 'ws');
      const errors = [];
      ws.onopen = () => {
        ws.send(JSON.stringify({ type: 'start_session', person: 'ann', condition: 'physical', trials: 1, sampler: 'rs', token: 'forged' }));
        ws.send(JSON.stringify({ type: 'reset' }));
      };
      ws.onmessage = (ev) => {
        const m = JSON.parse(ev.data);
        if (m.type === 'error') errors.push(m.message);
        if (errors.length === 2) { ws.close(); resolve(errors); }
      };
      setTimeout(() => resolve(errors), 5000);
    }), url);
    assert.equal(refused.length, 2, JSON.stringify(refused));
    for (const r of refused) assert.match(r, /only a paired tablet/);
    await page.fill('#person-name', 'Ann');
    await page.click('#person-form button[type=submit]');
    await page.locator('#people-list button', { hasText: 'Ann' }).waitFor();
    await shot(page, 'people');
    await axe(page, 'people', violations);
    // The Stop button is the largest thing on the screen and every target is at least 2 cm.
    await stopIsLargest(page, 'people');
    await tap(page, '#people-list button');
    await page.locator('#screen-setup').waitFor({ state: 'visible' });
    await shot(page, 'setup');
    await axe(page, 'setup', violations);
    // The stop taken before pairing is still latched: reset it as an operator would.

    // The physical session samples bearings at random (RS), the virtual one by active transfer
    // learning (ATL, from the installed training-domain file): the study's two phases.
    const asked = [];
    const basePose = () => page.evaluate(() => state.lastState && state.lastState.base && [state.lastState.base.x, state.lastState.base.y]);
    for (const [condition, sampler] of [['physical', 'rs'], ['virtual', 'atl']]) {
      await page.check(`input[name=condition][value=${condition}]`);
      await page.check(`input[name=sampler][value=${sampler}]`);
      await page.fill('#setup-trials', '3');
      const poseBefore = await basePose();
      const eventsBefore = ddsStopEvents(daemon).length;
      await tap(page, '#setup-start');
      asked.push(...await runTrials(page, 3, condition, violations));
      await page.locator('#screen-setup').waitFor({ state: 'visible', timeout: 15000 });
      if (condition === 'virtual') {
        // The base stayed where it was (its odometry in the daemon's BaseState) and never stopped.
        const poseAfter = await basePose();
        assert.ok(poseBefore && poseAfter && Math.hypot(poseAfter[0] - poseBefore[0], poseAfter[1] - poseBefore[1]) < 0.005,
          `the base moved in the virtual condition: ${JSON.stringify([poseBefore, poseAfter])}`);
        assert.equal(ddsStopEvents(daemon).length, eventsBefore, 'a StopEvent in the virtual condition');
      }
    }
    assert.equal(await watcher.locator('#screen-pair').isVisible(), true, 'the unpaired browser left the read-only view');
    const leaked = ['trial', 'object', 'virtual_object', 'virtual_robot', 'prompt', 'trial_result', 'session_end'].filter((t) => watcherSaw.has(t));
    assert.deepEqual(leaked, [], 'session messages sent to an unpaired browser');
    assert.ok(watcherSaw.has('state'), 'the unpaired browser gets the robot state');
    await tap(page, '#setup-sus');
    await page.locator('#screen-sus').waitFor({ state: 'visible' });
    const answers = [4, 2, 4, 2, 4, 2, 4, 2, 4, 1];
    for (let i = 0; i < 10; ++i) await page.check(`input[name=sus${i}][value="${answers[i]}"]`);
    await shot(page, 'sus');
    await axe(page, 'sus', violations);
    // A double tap on Send stores one questionnaire.
    await page.evaluate(() => { const f = document.getElementById('sus-form'); f.requestSubmit(); f.requestSubmit(); });
    await page.locator('#sus-result', { hasText: '77.5' }).waitFor();
    await tap(page, '#sus-back');
    await tap(page, '#setup-comfort');
    await page.locator('#screen-comfort').waitFor({ state: 'visible' });
    // Ann has no model of her own yet (the daemon runs the general one): the picture says so
    // rather than showing the general model's profile as hers.
    await page.locator('#comfort-text', { hasText: 'no model of your own' }).waitFor({ timeout: 15000 });
    assert.equal(await page.getAttribute('#comfort-person', 'points'), '');
    assert.ok((await page.getAttribute('#comfort-general', 'points')).split(' ').length === 36, 'the general profile: 36 bearings');
    await tap(page, '#comfort-personalize');
    await page.locator('#comfort-text', { hasText: 'In front of you the robot stops at' }).waitFor({ timeout: 60000 });
    assert.equal((await page.getAttribute('#comfort-person', 'points')).split(' ').length, 36, 'her profile: 36 bearings');
    const versions = JSON.parse(sql(store, "SELECT v.file_path FROM model_versions v JOIN persons p ON p.id = v.person_id WHERE p.external_id = 'ann'"));
    assert.deepEqual(versions.map((v) => v.file_path), [join(work, 'people', 'ann', 'model.pxbm')]);
    await shot(page, 'comfort');
    await axe(page, 'comfort', violations);
    await tap(page, '#comfort-back');
    await page.locator('#screen-setup').waitFor({ state: 'visible' });
    // The approach screen as the last trial left it: checked here, not mid-approach, where the
    // check's second would delay the Stop.
    await page.evaluate(() => show('activity'));
    await axe(page, 'activity', violations);
    await tap(page, '#activity-view');  // the other of the two views (from above, from the chair)
    await axe(page, `activity_${await page.getAttribute('#activity-view', 'aria-pressed') === 'true' ? 'chair' : 'above'}`, violations);
    // Stop stays the largest thing over the map on tablets and phones, upright and sideways.
    for (const [width, height] of [[1024, 1366], [768, 1024], [1280, 800], [800, 1280], [390, 844]]) {
      await page.setViewportSize({ width, height });
      await stopIsLargest(page, `activity at ${width}x${height}`);
    }
    await page.setViewportSize({ width: 1024, height: 1366 });
    await page.evaluate(() => show('setup'));

    // The store: 6 trials, 3 per condition, each a person stop with a distance and an answer.
    const trials = JSON.parse(sql(store, "SELECT t.condition, t.stop_source, t.stop_distance_m, t.answer FROM trials t JOIN sessions s ON s.id = t.session_id JOIN persons p ON p.id = s.person_id WHERE p.external_id = 'ann' ORDER BY t.id"));
    assert.equal(trials.length, 6, JSON.stringify(trials));
    assert.deepEqual(trials.map((t) => t.condition), ['physical', 'physical', 'physical', 'virtual', 'virtual', 'virtual']);
    trials.forEach((t, i) => {
      assert.equal(t.stop_source, 'person', JSON.stringify(t));
      assert.ok(t.stop_distance_m > 0.3 && t.stop_distance_m < 2.0, JSON.stringify(t));
      assert.equal(t.answer, asked[i].answer, `trial ${i + 1}: the answer tapped for the ${asked[i].object}`);
    });
    const samplers = JSON.parse(sql(store, "SELECT s.sampler, s.end_reason FROM sessions s JOIN persons p ON p.id = s.person_id WHERE p.external_id = 'ann' ORDER BY s.id"));
    // A virtual session's sampler is stored with its condition (learning/session).
    assert.deepEqual(samplers.map((s) => s.sampler), ['rs', 'atl-virtual'], JSON.stringify(samplers));
    assert.deepEqual(samplers.map((s) => s.end_reason), ['completed', 'completed'], JSON.stringify(samplers));
    const sus = JSON.parse(sql(store, 'SELECT score FROM sus_responses'));
    assert.deepEqual(sus.map((r) => r.score), [77.5]);
    // The daemon's DDS output: for each physical tap a user-stop StopEvent at the distance the
    // store holds, the robot on the commanded bearing, and the simulated base still after it.
    const events = ddsStopEvents(daemon);
    for (const t of trials.filter((x) => x.condition === 'physical')) {
      const ev = events.find((e) => Math.abs(e.stop_distance - t.stop_distance_m) < 1e-4);
      assert.ok(ev, `no StopEvent at ${t.stop_distance_m} m: ${JSON.stringify(events)}`);
      assert.equal(ev.user_stop, true, JSON.stringify(ev));
      assert.ok(ev.trigger_speed > 0.05, `the base was not moving when Stop was tapped: ${JSON.stringify(ev)}`);
      const off = Math.abs(Math.atan2(Math.sin(ev.bearing - ev.commanded_bearing), Math.cos(ev.bearing - ev.commanded_bearing)));
      assert.ok(off < 10 * Math.PI / 180, `stopped ${off} rad off the sampled bearing: ${JSON.stringify(ev)}`);
      assert.ok(ev.moved_after_m < 0.005, `the base moved ${ev.moved_after_m} m after its stop: ${JSON.stringify(ev)}`);
    }

    // The pairing survives a restart of the companion: the page reconnects by itself, its token
    // is still good, and it is the paired tablet again.
    companion.kill('SIGTERM');
    await waitFor(() => companion.exitCode !== null, 15000, 'the companion to stop');
    await page.locator('#link', { hasText: 'Not connected' }).waitFor({ timeout: 10000 });
    [companion] = await serve(port);
    await page.locator('#link', { hasText: /^Connected to the robot$/ }).waitFor({ timeout: 30000 });
    await page.waitForFunction(() => state.ws.readyState === WebSocket.OPEN && state.welcomed, null, { timeout: 10000 });
    await page.locator('#screen-setup').waitFor({ state: 'visible', timeout: 10000 });
    assert.equal(await page.evaluate(() => state.paired), true, 'not paired after the restart');

    // Fail-safe link: the page goes away mid-approach; the base halts, and the app says why.
    await page.check('input[name=condition][value=physical]');
    await page.fill('#setup-trials', '2');
    await tap(page, '#setup-start');
    await page.locator('#activity-progress', { hasText: 'Trial 1 of 2' }).waitFor({ timeout: 60000 }).catch(async (e) => {
      throw new Error(`${e.message}: the app says '${await page.textContent('#activity-text')}'`);
    });
    await sleep(1200);
    // The companion sends a Stop (source link-lost) and ends the session, whose last act is to
    // cancel the approach: whichever of the two reaches the daemon first ends the approach (one
    // StopEvent), and the Stop leaves the base latched (checked when the page comes back).
    const linkHalt = async (since, what) => {
      const ev = await waitFor(() => ddsStopEvents(daemon)[since], 20000, what);
      assert.ok(ev.moved_after_m < 0.005, `the base moved after the link-loss stop: ${JSON.stringify(ev)}`);
      return ev;
    };
    const before = ddsStopEvents(daemon).length;
    const closedAt = Date.now();
    await page.close();
    await waitFor(() => /fail-safe link: .*Stop sent/.test(companion.output), 10000, 'the companion to stop the base');
    const closedHalt = await linkHalt(before, 'the base to halt');
    // Closing the page is noticed at once; the rest is braking. At rest within 2 s of the close.
    const closedMs = closedHalt.rest_unix_ms - closedAt;
    assert.ok(closedMs < 2000, `at rest ${closedMs} ms after the page closed`);
    page = await context.newPage();
    await page.goto(url);
    await page.locator('#notice-text', { hasText: 'lost its connection' }).waitFor({ timeout: 15000 });
    await page.waitForFunction(() => state.lastState && state.lastState.base && state.lastState.base.latched, null, { timeout: 10000 })
      .catch(async (e) => { throw new Error(`${e.message}: the base is not latched after the link-loss Stop: ${await page.evaluate(() => JSON.stringify(state.lastState))}`); });
    await shot(page, 'link_lost');
    await axe(page, 'link_lost', violations);
    const aborted = JSON.parse(sql(store, "SELECT stop_source FROM trials ORDER BY id DESC LIMIT 1"));
    assert.equal(aborted[0].stop_source, 'aborted', 'the link-loss stop is not a preference');

    // The tablet goes quiet with its page still open (a hung app, Wi-Fi that drops packets but
    // not the connection): no message for the link timeout halts the base too.
    await tap(page, '#notice-ok');
    await page.locator('#people-list button', { hasText: 'Ann' }).waitFor();
    await tap(page, '#people-list button');
    await page.locator('#screen-setup').waitFor({ state: 'visible' });
    await page.check('input[name=condition][value=physical]');
    await page.fill('#setup-trials', '2');
    await tap(page, '#setup-start');
    await page.locator('#activity-progress', { hasText: 'Trial 1 of 2' }).waitFor({ timeout: 60000 });
    await sleep(800);
    const beforeQuiet = ddsStopEvents(daemon).length;
    const lastPing = await page.evaluate(() => { for (let id = 1; id < 10000; ++id) clearInterval(id); return Date.now(); });  // no more pings
    await waitFor(() => /fail-safe link: no word from the tablet .*Stop sent/.test(companion.output), 10000, 'the companion to notice the silence');
    const quietHalt = await linkHalt(beforeQuiet, 'the base to halt after the silence');
    // The link timeout (1 s) after the last message, then braking: at rest within 3 s.
    const quietMs = quietHalt.rest_unix_ms - lastPing;
    assert.ok(quietMs < 3000, `at rest ${quietMs} ms after the tablet went quiet`);
    await page.locator('#notice-text', { hasText: 'no word from the tablet' }).waitFor({ timeout: 15000 });

    // Camera AR on a second tablet (IWER's emulated AR device, chromium's own WebGL).
    const arCode = /pairing code: (\d{6})/.exec(execFileSync(join(build, 'app', 'proxbase-companion'), ['pair', '--state', state], { encoding: 'utf8' }))[1];
    const arContext = await browser.newContext({ viewport: { width: 360, height: 640 }, hasTouch: true, bypassCSP: true });
    await arContext.addInitScript({ content: arTablet });
    const arPage = await arContext.newPage();
    let lastRobot = null;
    arPage.on('websocket', (ws) => ws.on('framereceived', (f) => {
      const m = JSON.parse(f.payload);
      if (m.type === 'virtual_robot') lastRobot = m;
    }));
    await arPage.goto(url);
    await arPage.fill('#pair-code', arCode);
    await arPage.click('#pair-form button[type=submit]');
    await arPage.locator('#people-list button', { hasText: 'Ann' }).waitFor();
    await arTap(arPage, '#people-list button');
    await arPage.locator('#screen-setup').waitFor({ state: 'visible' });
    await arPage.check('input[name=condition][value=virtual]');
    await arPage.check('input[name=sampler][value=rs]');
    await arPage.fill('#setup-trials', '2');
    // The camera view is started on the setup screen, before any approach (starting it can hold
    // the page longer than the link timeout).
    await arPage.locator('#setup-ar').waitFor({ state: 'visible', timeout: 5000 });
    await shot(arPage, 'setup_ar');
    await arPage.click('#setup-ar');
    await arPage.waitForFunction(() => ProxbaseAr.running() && ProxbaseAr.framesRendered() > 0, null, { timeout: 15000 }).catch(async (e) => {
      throw new Error(`${e.message}: ${await arPage.evaluate(() => JSON.stringify([ProxbaseAr.running(), ProxbaseAr.framesRendered(), document.getElementById('ar-status').textContent]))}`);
    });
    await axe(arPage, 'setup_ar', violations);
    await arTap(arPage, '#setup-start');
    await arPage.locator('#activity-progress', { hasText: 'Trial 1 of 2' }).waitFor({ timeout: 60000 });
    // (If the session was cut short here, the page went silent: the long gaps say when.)
    assert.equal(await arPage.textContent('#activity-ar'), 'Leave the camera view',
      `the camera view ended; gaps > 400 ms between the page's messages: ${await arPage.evaluate(() => JSON.stringify(window.sendGaps.filter((g) => g[0] > 400)))}`);
    await stopIsLargest(arPage, 'the camera view');
    await shot(arPage, 'activity_virtual_ar');
    for (let k = 1; k <= 2; ++k) {
      await arPage.locator('#activity-progress', { hasText: `Trial ${k} of 2` }).waitFor({ timeout: 60000 });
      await arPage.locator('#activity-text', { hasText: 'Here it comes' }).waitFor({ timeout: 30000 });
      await arPage.locator('#ar-status', { hasText: 'm from you' }).waitFor({ timeout: 15000 });
      if (k > 1) await sleep(1000);
      await arTap(arPage, '#stop');
      await arPage.locator('#screen-question').waitFor({ state: 'visible', timeout: 60000 });
      // The robot has stopped where the last virtual_robot message put it. Turned toward that
      // bearing and tilted down to the floor at that distance, the tablet must show the robot in
      // the middle of its view: the camera image's own pixels (the page hidden while taken).
      await sleep(300);
      const { distance_m: d, bearing_deg: b } = lastRobot;
      const pitch = -Math.atan2(TABLET_EYE_M, d) * 180 / Math.PI;
      await arPage.evaluate(([yaw, p]) => window.turnTablet(yaw, p), [b, pitch]);
      await sleep(300);
      await arPage.evaluate(() => { document.getElementById('app').style.visibility = 'hidden'; });
      const png = (await arPage.screenshot()).toString('base64');
      await arPage.evaluate(() => { document.getElementById('app').style.visibility = ''; });
      const blob = await arPage.evaluate(async (data) => {
        const image = await createImageBitmap(await (await fetch(`data:image/png;base64,${data}`)).blob());
        const c = new OffscreenCanvas(image.width, image.height).getContext('2d');
        c.drawImage(image, 0, 0);
        const px = c.getImageData(0, 0, image.width, image.height).data;
        const robot = (x, y) => {
          const i = 4 * (y * image.width + x);
          return px[i] > 60 && px[i] > 3 * px[i + 1] && px[i] > 2 * px[i + 2];
        };
        let n = 0, sx = 0, sy = 0;
        for (let y = 0; y < image.height; ++y) {
          for (let x = 0; x < image.width; ++x) if (robot(x, y)) { ++n; sx += x; sy += y; }
        }
        return { n, cx: n ? sx / n : NaN, cy: n ? sy / n : NaN, centre: robot(image.width >> 1, image.height >> 1),
                 width: image.width, height: image.height };
      }, png);
      const where = `trial ${k}: robot at ${d.toFixed(2)} m, ${b.toFixed(0)} deg: ${JSON.stringify(blob)}`;
      assert.ok(blob.n > 500, `the robot is not drawn; ${where}`);
      assert.ok(blob.centre, `the middle of the view is not the robot; ${where}`);
      assert.ok(Math.abs(blob.cx - blob.width / 2) < 0.05 * blob.width, `the robot is not ahead of the turned tablet; ${where}`);
      await arPage.evaluate(() => window.turnTablet(0, 0));
      if (k === 1) {
        await shot(arPage, 'question_ar');
        await axe(arPage, 'question_ar', violations);
      }
      await arTap(arPage, '#answer-0');
    }
    await arPage.locator('#activity-text', { hasText: 'All done' }).waitFor({ timeout: 60000 });
    await arPage.waitForFunction(() => !ProxbaseAr.running(), null, { timeout: 10000 });
    // The approach screen in the camera view, checked after the session (mid-approach the
    // check's pause could reach the link timeout).
    await arPage.locator('#screen-setup').waitFor({ state: 'visible', timeout: 15000 });
    await arPage.click('#setup-ar');
    await arPage.waitForFunction(() => ProxbaseAr.running(), null, { timeout: 15000 });
    await arPage.evaluate(() => show('activity'));
    await axe(arPage, 'activity_virtual_ar', violations);
    await arPage.evaluate(() => ProxbaseAr.end());
    const arTrials = JSON.parse(sql(store, "SELECT t.condition, t.stop_source FROM trials t JOIN sessions s ON s.id = t.session_id WHERE s.id = (SELECT MAX(id) FROM sessions)"));
    assert.deepEqual(arTrials, [{ condition: 'virtual', stop_source: 'person' }, { condition: 'virtual', stop_source: 'person' }]);
    await arContext.close();

    assert.deepEqual(violations, [], violations.join('\n'));
    assert.deepEqual(foreign, [], 'requests to anywhere but the robot');
    assert.deepEqual(cspErrors, [], 'the robot\'s Content Security Policy refused part of the app');
    console.log(`page load to interactive: ${interactiveMs} ms; fail-safe link: at rest ${closedMs.toFixed(0)} ms after the page closed, ${quietMs.toFixed(0)} ms after the tablet went quiet (link timeout 1 s)`);
    await watcherContext.close();
  } catch (e) {
    console.error(`--- companion output:\n${companion ? companion.output.slice(-4000) : '(not started)'}`);
    console.error(`--- daemon output:\n${daemon.output.slice(-4000)}`);
    throw e;
  } finally {
    if (browser) await browser.close();
    for (const c of [companion, daemon]) if (c && c.exitCode === null) c.kill('SIGTERM');
    await sleep(500);
    if (daemon.exitCode === null) await waitFor(() => daemon.exitCode !== null, 10000, 'the daemon to stop').catch(() => daemon.kill('SIGKILL'));
  }
});

// The reaction-time task (issue 26): timed on the tablet, sent once, summarised and stored by the
// companion, shown back tap by tap; Stop stays on screen and works during it.
test('a_reaction_test_from_a_paired_tablet_is_timed_on_the_tablet_stored_and_shown', { timeout: 240000 }, async () => {
  const work = mkdtempSync(join(tmpdir(), 'proxbase_companion_reaction_'));
  const pki = join(work, 'pki');
  const proxbase = join(build, 'app', 'proxbase');
  execFileSync(proxbase, ['security', 'init', pki], { stdio: 'ignore' });
  execFileSync(proxbase, ['security', 'add', 'robot', '--pki', pki, '--role', 'daemon,tracker,simulator'], { stdio: 'ignore' });
  const domain = String(210 + (process.pid % 20));
  const common = ['--set', `dds.security.pki=${pki}`, '--set', `dds.domain=${domain}`];
  const daemon = start('daemon', join(build, 'tests', 'companion', 'inproc_daemon'),
    [...common, '--set', 'dds.security.identity=robot', '--set', 'loop.fifo_priority=0',
     '--set', 'loop.lock_memory=false'], echo);
  const store = join(work, 'store.db');
  const state = join(work, 'state');
  let companion;
  let browser;
  const violations = [];
  try {
    await waitFor(() => daemon.output.includes('inproc_daemon: active') || daemon.exitCode !== null, 60000, 'the daemon');
    assert.match(daemon.output, /inproc_daemon: active/, daemon.output);
    companion = start('companion', join(build, 'app', 'proxbase-companion'),
      ['serve', ...common, '--plain-http', '--listen', '127.0.0.1', '--port', '0', '--state', state,
       '--store', store, '--link-timeout', '1.0'], echo);
    const serving = await waitFor(() => /serving http:\/\/127\.0\.0\.1:(\d+)\//.exec(companion.output) || (companion.exitCode !== null && 'dead'), 30000, 'the companion');
    assert.notEqual(serving, 'dead', companion.output);
    const url = `http://127.0.0.1:${serving[1]}/`;
    const code = /pairing code: (\d{6})/.exec(execFileSync(join(build, 'app', 'proxbase-companion'), ['pair', '--state', state], { encoding: 'utf8' }))[1];

    browser = await chromium.launch({ executablePath: chromiumPath, args: ['--no-sandbox'] });
    const context = await browser.newContext({ viewport: { width: 1024, height: 1366 }, hasTouch: true });
    const page = await context.newPage();
    const sent = [];
    page.on('websocket', (ws) => ws.on('framesent', (f) => sent.push(JSON.parse(f.payload))));
    await page.goto(url);
    await page.fill('#pair-code', code);
    await page.click('#pair-form button[type=submit]');
    await page.locator('#screen-people').waitFor({ state: 'visible' });
    await page.fill('#person-name', 'Bea');
    await page.click('#person-form button[type=submit]');
    await page.locator('#people-list button', { hasText: 'Bea' }).waitFor();
    await tap(page, '#people-list button');
    await page.locator('#screen-setup').waitFor({ state: 'visible' });
    // Not measured yet: the robot's prior (personalize::kReactionTimePriorS) is named.
    await page.locator('#setup-reaction-time', { hasText: 'not measured yet — the robot assumes 0.5 s' }).waitFor();

    await tap(page, '#setup-reaction');
    await page.locator('#screen-reaction').waitFor({ state: 'visible' });
    assert.equal(await page.textContent('#reaction-title'), 'Tap the circle as soon as it turns green');
    await shot(page, 'reaction_start');
    await axe(page, 'reaction_start', violations);
    // One target of at least 40 % of the screen's short side, wholly above Stop, which stays the
    // largest thing on screen: tablets and phones, upright and sideways.
    const targetFits = async (label) => {
      const g = await page.evaluate(() => {
        const t = document.getElementById('reaction-target').getBoundingClientRect();
        const s = document.getElementById('stop').getBoundingClientRect();
        return { w: t.width, h: t.height, bottom: t.bottom, top: t.top, stopTop: s.top, short: Math.min(innerWidth, innerHeight) };
      });
      assert.ok(Math.min(g.w, g.h) >= 0.4 * g.short, `${label}: the target is ${g.w}x${g.h} px, under 40 % of ${g.short} px`);
      assert.ok(g.top >= 0 && g.bottom <= g.stopTop, `${label}: the target is not wholly above Stop: ${JSON.stringify(g)}`);
    };
    for (const [width, height] of [[1024, 1366], [768, 1024], [1280, 800], [800, 1280], [390, 844]]) {
      await page.setViewportSize({ width, height });
      await tap(page, '#reaction-back');
      await sleep(750);  // a second tap on the same button within 700 ms is a double tap
      await tap(page, '#setup-reaction');  // opened again at this size (scrolled as it needs)
      await stopIsLargest(page, `reaction at ${width}x${height}`);
      await targetFits(`reaction at ${width}x${height}`);
    }
    await page.setViewportSize({ width: 1024, height: 1366 });
    await tap(page, '#reaction-back');
    await sleep(750);
    await tap(page, '#setup-reaction');

    // Five taps after the target turns green, each a scripted while after the test sees it (so
    // the tablet's time must be at least that); one tap too early, before the second; Stop tapped
    // during the fourth wait.
    const delays = [0.45, 0.55, 0.5, 0.6, 0.5];
    await tap(page, '#reaction-target');  // "Tap here to begin"
    for (let k = 0; k < delays.length; ++k) {
      if (k === 1) {
        await sleep(800);  // past the double-touch window (700 ms), before the shortest wait (1.5 s)
        assert.equal(await page.evaluate(() => document.getElementById('reaction-target').classList.contains('on')), false);
        await tap(page, '#reaction-target');
        await page.locator('#reaction-text', { hasText: 'a little early' }).waitFor({ timeout: 2000 });
        await shot(page, 'reaction_too_early');
      }
      if (k === 3) {
        await tap(page, '#stop');
        await page.locator('#link', { hasText: 'Stop sent to the robot' }).waitFor({ timeout: 5000 });
        assert.equal(await page.locator('#screen-reaction').isVisible(), true, 'the Stop ended the task');
      }
      await page.locator('#reaction-target.on').waitFor({ timeout: 10000 });
      if (k === 0) await shot(page, 'reaction_green');
      await sleep(delays[k] * 1000);
      await tap(page, '#reaction-target');
      if (k === 0) await axe(page, 'reaction_waiting', violations);  // the dark target (a wait after the tap)
    }
    await page.locator('#reaction-summary', { hasText: 'Your reaction time:' }).waitFor({ timeout: 10000 });
    await shot(page, 'reaction_result');
    await axe(page, 'reaction_result', violations);

    // What the tablet sent: one reaction_test, the early tap negative among them.
    const tests = sent.filter((m) => m.type === 'reaction_test');
    assert.equal(tests.length, 1, JSON.stringify(tests));
    const taps = tests[0].taps_s;
    assert.equal(tests[0].person, 'bea');
    assert.equal(taps.length, 6, JSON.stringify(taps));
    assert.ok(taps[1] < 0, `the early tap: ${JSON.stringify(taps)}`);
    const onTarget = [taps[0], ...taps.slice(2)];
    onTarget.forEach((t, k) => assert.ok(t >= delays[k] - 0.02 && t < delays[k] + 1.5,
      `tap ${k + 1}: ${t} s measured, tapped ${delays[k]} s after the test saw green: ${JSON.stringify(taps)}`));
    // The store: one test, every tap with whether it counted, the kept ones plausible.
    const rows = JSON.parse(sql(store, "SELECT r.taps_json, r.kept_json, r.reaction_time_s FROM reaction_tests r JOIN persons p ON p.id = r.person_id WHERE p.external_id = 'bea'"));
    assert.equal(rows.length, 1, JSON.stringify(rows));
    const storedTaps = JSON.parse(rows[0].taps_json), kept = JSON.parse(rows[0].kept_json);
    assert.deepEqual(storedTaps, taps);
    assert.equal(kept[1], false, 'the early tap counted');
    const keptTaps = storedTaps.filter((_, i) => kept[i]);
    assert.ok(keptTaps.length >= 3 && keptTaps.length <= 5, JSON.stringify(rows));
    for (const t of keptTaps) assert.ok(t >= 0.15 && t <= 2, `a kept tap of ${t} s`);
    // Shown as measured: the median of the kept taps, how many counted, each tap's fate.
    const summary = await page.textContent('#reaction-summary');
    assert.equal(summary, `Your reaction time: ${rows[0].reaction_time_s.toFixed(2)} s (${keptTaps.length} of 6 taps counted)`);
    const items = await page.locator('#reaction-taps li').allTextContents();
    assert.equal(items.length, 6, JSON.stringify(items));
    assert.equal(items[1], 'before green: too early, not counted');
    items.forEach((text, i) => { if (i !== 1) assert.match(text, kept[i] ? /^\d\.\d\d s: counted$/ : /not counted/, text); });
    assert.equal(await page.locator('#reaction-again').isVisible(), true);
    await stopIsLargest(page, 'reaction result');

    // Measure again starts afresh; back on the setup screen the time is the person's, and a
    // reloaded page has it from the companion's people list.
    await tap(page, '#reaction-again');
    await page.locator('#reaction-target', { hasText: 'Tap here to begin' }).waitFor({ state: 'visible' });
    await tap(page, '#reaction-back');
    const shown = `Your reaction time: ${rows[0].reaction_time_s.toFixed(2)} s.`;
    await page.locator('#setup-reaction-time', { hasText: shown }).waitFor();
    await page.reload();
    await page.locator('#people-list button', { hasText: 'Bea' }).waitFor();
    await tap(page, '#people-list button');
    await page.locator('#setup-reaction-time', { hasText: shown }).waitFor();
    assert.deepEqual(violations, [], violations.join('\n'));
  } catch (e) {
    console.error(`--- companion output:\n${companion ? companion.output.slice(-4000) : '(not started)'}`);
    console.error(`--- daemon output:\n${daemon.output.slice(-4000)}`);
    throw e;
  } finally {
    if (browser) await browser.close();
    for (const c of [companion, daemon]) if (c && c.exitCode === null) c.kill('SIGTERM');
    await sleep(500);
    if (daemon.exitCode === null) await waitFor(() => daemon.exitCode !== null, 10000, 'the daemon to stop').catch(() => daemon.kill('SIGKILL'));
  }
});
