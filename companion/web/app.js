// The companion app: plain JavaScript, no framework, every file served by the robot.
// One WebSocket to the companion (JSON messages, companion/README.md). A Stop is sent from any
// browser, paired or not; everything else needs this tablet to be paired.
'use strict';

const SUS_ITEMS = [
  'I think that I would like to use this robot frequently.',
  'I found the robot unnecessarily complex.',
  'I thought the robot was easy to use.',
  'I think that I would need the support of a technical person to be able to use this robot.',
  'I found the various functions in this robot were well integrated.',
  'I thought there was too much inconsistency in this robot.',
  'I would imagine that most people would learn to use this robot very quickly.',
  'I found the robot very cumbersome to use.',
  'I felt very confident using the robot.',
  'I needed to learn a lot of things before I could get going with this robot.',
];
const TAP_DEBOUNCE_MS = 700;  // a shaky or double touch counts once
const PING_MS = 250;          // the fail-safe link: the companion expects to hear from us

const $ = (id) => document.getElementById(id);
const state = {
  ws: null, token: localStorage.getItem('proxbase.token') || '', paired: false,
  people: [], person: null, screen: null, prompt: null, sessionRunning: false,
  lastTap: new Map(), condition: 'physical', lastState: null, arSupported: false,
  // The reaction-time task's settings, from the companion's welcome (personalize's constants).
  reactionTaps: 5, reactionMaxTaps: 10, reactionPrior: 0.5,
};

function show(name) {
  for (const s of document.querySelectorAll('.screen')) s.hidden = s.id !== 'screen-' + name;
  state.screen = name;
  if (name !== 'reaction') reactionCancel();
}

function send(message) {
  if (state.ws && state.ws.readyState === WebSocket.OPEN) {
    state.ws.send(JSON.stringify(message));
    return true;
  }
  return false;
}

// True once per element per debounce window: a shaky or double touch counts once.
function firstTap(element) {
  const now = performance.now();
  if (now - (state.lastTap.get(element) || -1e9) < TAP_DEBOUNCE_MS) return false;
  state.lastTap.set(element, now);
  return true;
}

// One tap per element per debounce window, on pointerdown (the fastest event a touch gives), or
// on `on` where the action needs the user activation only a touch's release gives.
function onTap(element, action, on = 'pointerdown') {
  const fire = (event) => {
    event.preventDefault();
    if (firstTap(element)) action();
  };
  element.addEventListener(on, fire);
  element.addEventListener('keydown', (e) => { if (e.key === 'Enter' || e.key === ' ') fire(e); });
  if (on !== 'click') element.addEventListener('click', (e) => e.preventDefault());
}

// A form's submit, debounced like a tap (a double tap on "Add" adds one person, on "Send" one
// questionnaire).
function onSubmit(form, action) {
  form.addEventListener('submit', (e) => {
    e.preventDefault();
    if (firstTap(form)) action();
  });
}

// What only a paired tablet is shown: an unpaired browser keeps the read-only view (the robot's
// state and Stop). The companion sends these to paired tablets only; this is the app's own guard.
const SESSION_MESSAGES = new Set(['trial', 'object', 'virtual_object', 'virtual_robot', 'prompt', 'trial_result', 'session_end']);

function setLink(text, cls) {
  const el = $('link');
  el.textContent = text;
  el.className = 'link ' + (cls || '');
}

function connect() {
  const url = (location.protocol === 'https:' ? 'wss://' : 'ws://') + location.host + '/ws';
  const ws = new WebSocket(url);
  state.ws = ws;
  ws.onopen = () => {
    state.welcomed = false;
    setLink('Connected to the robot', 'ok');
    send({ type: 'hello', token: state.token });
  };
  ws.onclose = () => {
    setLink('Not connected to the robot — trying again…', 'bad');
    setTimeout(connect, 1000);
  };
  ws.onmessage = (event) => handle(JSON.parse(event.data));
}

function handle(m) {
  if (SESSION_MESSAGES.has(m.type) && !state.paired) return;
  switch (m.type) {
    case 'welcome':
      state.welcomed = true;
      state.paired = m.paired;
      state.people = m.people || [];
      if (m.reaction_taps) state.reactionTaps = m.reaction_taps;
      if (m.reaction_max_taps) state.reactionMaxTaps = m.reaction_max_taps;
      if (m.reaction_time_prior_s) state.reactionPrior = m.reaction_time_prior_s;
      syncPerson();
      showNotice(m.link_notice);
      if (!m.paired) {
        show('pair');
        const code = new URLSearchParams(location.hash.slice(1)).get('pair');
        if (code) $('pair-code').value = code;
      } else if (!m.session_running || !['activity', 'question'].includes(state.screen)) {
        renderPeople();
        // A reconnect during the reaction-time task keeps it: its taps are timed on this tablet.
        // Taps sent but not answered before the connection went: the person is asked again.
        if (!(state.screen === 'reaction' && state.person)) show(state.person ? 'setup' : 'people');
        else if (reaction.phase === 'sending') {
          reaction.phase = 'done';
          $('reaction-text').textContent = 'The connection to the robot was lost before it answered. Please measure again.';
          $('reaction-again').hidden = false;
        }
      }
      break;
    case 'paired':
      state.token = m.token;
      localStorage.setItem('proxbase.token', m.token);
      history.replaceState(null, '', location.pathname);
      break;
    case 'pair_refused':
      $('pair-message').textContent = m.message;
      break;
    case 'people':
      state.people = m.people;
      syncPerson();
      renderPeople();
      break;
    case 'state':
      state.lastState = m;
      $('robot-status').textContent = describeRobot(m);
      // A Stop outside a session (from any browser) keeps the base latched until released here.
      $('release').hidden = !(state.paired && m.base_seen && m.base && m.base.latched && !m.session_running);
      if (m.link_notice) showNotice(m.link_notice);
      if (state.condition === 'physical') drawMap(m);
      break;
    case 'trial':
      state.condition = m.condition;
      $('activity-progress').textContent = `Trial ${m.k} of ${m.n}`;
      state.fetching = m.condition === 'virtual';
      $('activity-text').textContent = m.condition === 'virtual'
        ? 'Watch the robot on the screen.'
        : 'The robot is coming. Press STOP when it is as close as you like.';
      updateAr();
      show('activity');
      break;
    case 'object':
      // The study's activity: the robot fetches this object, brings it from the sampled side,
      // and asks about it after the stop.
      $('activity-object-name').textContent = m.object;
      $('activity-object').hidden = false;
      $('map-parcel').setAttribute('display', 'inline');
      break;
    case 'virtual_object':
      // The virtual condition's fetch: the object lies somewhere in the room until the robot
      // has it.
      $('activity-text').textContent = `The robot goes to fetch the ${$('activity-object-name').textContent}.`;
      placeParcel(...onMap(m.distance_m, m.bearing_deg));
      break;
    case 'virtual_robot':
      if (!m.fetching && state.fetching) {
        state.fetching = false;
        $('activity-text').textContent = 'Here it comes. Press STOP when it is as close as you like.';
      }
      drawVirtual(m.distance_m, m.bearing_deg, !m.fetching || m.carrying);
      ProxbaseAr.place(m.distance_m, m.bearing_deg);
      break;
    case 'prompt':
      state.prompt = m;
      $('question-text').textContent = `The robot brings you the ${m.object}. ${m.question}`;
      $('answer-0').textContent = m.answers[0];
      $('answer-1').textContent = m.answers[1];
      show('question');
      break;
    case 'trial_result':
      $('activity-text').textContent = m.stop_distance_m != null
        ? `The robot stopped ${(m.stop_distance_m * 100).toFixed(0)} cm from you.`
        : 'The robot stopped.';
      if (state.screen === 'question' && !state.prompt) show('activity');
      break;
    case 'session_end':
      state.sessionRunning = false;
      ProxbaseAr.end();
      state.prompt = null;
      $('activity-text').textContent = m.reason === 'completed'
        ? 'All done — thank you!' : `The session ended (${m.reason}).`;
      setTimeout(() => { if (state.screen === 'activity') show('setup'); }, 1500);
      break;
    case 'comfort':
      drawComfort(m);
      break;
    case 'reaction_recorded':
      showReactionResult(m);
      break;
    case 'sus_recorded':
      $('sus-result').textContent = `Thank you. Your score: ${m.score.toFixed(1)} of 100.`;
      break;
    case 'personalized':
      $('comfort-text').textContent = `The robot learned from your stops (model ${m.model_version}).`;
      setTimeout(() => send({ type: 'comfort', person: state.person.id }), 1500);
      break;
    case 'reset_ack':
      setLink(m.sent ? 'The robot may move again' : 'The robot could NOT be released!', m.sent ? 'ok' : 'bad');
      break;
    case 'stop_ack':
      setLink(m.sent ? 'Stop sent to the robot' : 'Stop could NOT be sent!', m.sent ? 'ok' : 'bad');
      break;
    case 'error':
      $('activity-text').textContent = m.message;
      $('pair-message').textContent = m.message;
      if (state.screen === 'reaction' && reaction.phase === 'sending') {
        reaction.phase = 'done';
        $('reaction-text').textContent = `The robot could not take your taps (${m.message}).`;
        $('reaction-again').hidden = false;
      }
      break;
  }
}

function showNotice(text) {
  $('notice').hidden = !text;
  $('notice-text').textContent = text || '';
}

function renderPeople() {
  const list = $('people-list');
  list.replaceChildren();
  for (const p of state.people) {
    const li = document.createElement('li');
    const b = document.createElement('button');
    b.type = 'button';
    b.className = 'primary';
    b.textContent = p.name;
    b.dataset.person = p.id;
    onTap(b, () => { state.person = p; $('setup-name').textContent = p.name; renderReactionTime(); show('setup'); });
    li.append(b);
    list.append(li);
  }
}

// The chosen person as the companion last listed them (their reaction time may have changed).
function syncPerson() {
  if (!state.person) return;
  const p = state.people.find((q) => q.id === state.person.id);
  if (p) state.person = p;
  renderReactionTime();
}

function seconds(t) { return `${t.toFixed(2)} s`; }

function renderReactionTime() {
  const p = state.person;
  if (!p) return;
  $('setup-reaction-time').textContent = p.reaction_time_s != null
    ? `Your reaction time: ${seconds(p.reaction_time_s)}. The robot uses it to learn from your stops.`
    : `Your reaction time: not measured yet — the robot assumes ${Number(state.reactionPrior.toFixed(2))} s.`;
}

// The reaction-time task. The robot learns where you want it to stop from where you press Stop,
// corrected by how long a press takes you. Each of state.reactionTaps repetitions waits a
// random 1.5 to 4 s, then turns the target green; the time is measured here, on the page's
// monotonic clock (no network in it): from the requestAnimationFrame timestamp of the frame that
// first paints the target green to the pointerdown's timeStamp. A tap before green is too early:
// said kindly and that repetition asked again (it is sent too, negative: the companion drops
// anticipations, and lapses). No time limit on a tap. Stop stays on screen and works throughout.
const reaction = { phase: 'idle', taps: [], done: 0, timer: 0, generation: 0, onset: 0, plannedAt: 0, lastTap: -1e9 };
const REACTION_WAIT_MS = [1500, 4000];

function reactionCancel() {
  clearTimeout(reaction.timer);
  ++reaction.generation;  // a frame already asked for does not turn the target on
  reaction.phase = 'idle';
}

function setTarget(cls, text) {
  const t = $('reaction-target');
  t.className = 'reaction-target' + (cls ? ' ' + cls : '');
  t.textContent = text;
}

// The target wholly above Stop (Stop covers the bottom of the screen), with as much of the
// words above it in view as there is room for: scrolled only as far as that needs.
function reactionInView() {
  const t = $('reaction-target').getBoundingClientRect(), stop = $('stop').getBoundingClientRect();
  if (t.height === 0) return;
  if (t.bottom > stop.top - 8) window.scrollBy(0, Math.min(t.bottom - stop.top + 16, t.top - 8));
  else if (t.top < 0) window.scrollBy(0, t.top - 8);
}

function reactionOpen() {
  reactionCancel();
  reaction.taps = [];
  reaction.done = 0;
  $('reaction-result').hidden = true;
  $('reaction-again').hidden = true;
  $('reaction-target').hidden = false;
  $('reaction-title').textContent = 'Tap the circle as soon as it turns green';
  setTarget('idle', 'Tap here to begin');
  $('reaction-text').textContent = `We do this ${state.reactionTaps} times. Each time, wait until the circle ` +
    'turns green, then tap it. There is no hurry before you begin.';
  show('reaction');
  window.scrollTo(0, 0);
  reactionInView();
}

// One repetition: the target dark, then green after a random wait.
function reactionArm() {
  reaction.phase = 'waiting';
  setTarget('', 'Wait…');
  const generation = ++reaction.generation;
  const wait = REACTION_WAIT_MS[0] + Math.random() * (REACTION_WAIT_MS[1] - REACTION_WAIT_MS[0]);
  reaction.plannedAt = performance.now() + wait;
  reaction.timer = setTimeout(() => requestAnimationFrame((frame) => {
    if (generation !== reaction.generation || reaction.phase !== 'waiting') return;
    setTarget('on', 'Tap now!');  // painted in this frame
    reaction.onset = frame;
    reaction.phase = 'on';
  }), wait);
  reactionInView();
}

function reactionTap(event) {
  event.preventDefault();
  const at = event.timeStamp;
  if (at - reaction.lastTap < TAP_DEBOUNCE_MS) return;  // a shaky or double touch counts once
  const n = state.reactionTaps;
  const record = (s) => reaction.taps.push(Math.round(Math.min(3600, Math.max(-60, s)) * 1e4) / 1e4);
  switch (reaction.phase) {
    case 'idle':
      reaction.lastTap = at;
      reaction.taps = [];
      reaction.done = 0;
      $('reaction-text').textContent = `1 of ${n}: wait for green…`;
      reactionArm();
      return;
    case 'waiting':
      reaction.lastTap = at;
      clearTimeout(reaction.timer);
      record((at - reaction.plannedAt) / 1000);  // before the target was on: negative
      $('reaction-text').textContent = 'That was a little early — no problem. Wait until the circle is ' +
        `green, then tap. Let's do number ${reaction.done + 1} again.`;
      if (reaction.taps.length >= state.reactionMaxTaps) reactionFinish(); else reactionArm();
      return;
    case 'on':
      reaction.lastTap = at;
      record((at - reaction.onset) / 1000);
      ++reaction.done;
      if (reaction.done >= n || reaction.taps.length >= state.reactionMaxTaps) {
        reactionFinish();
      } else {
        $('reaction-text').textContent = `Good. ${reaction.done + 1} of ${n}: wait for green…`;
        reactionArm();
      }
      return;
    default:  // sending, done
  }
}

function reactionFinish() {
  reactionCancel();
  reaction.phase = 'sending';
  setTarget('', 'Done');
  $('reaction-target').hidden = true;
  if (send({ type: 'reaction_test', person: state.person.id, taps_s: reaction.taps })) {
    $('reaction-text').textContent = 'Thank you. One moment…';
  } else {
    reaction.phase = 'done';
    $('reaction-text').textContent = 'Not connected to the robot — your taps were not sent. Try again in a moment.';
    $('reaction-again').hidden = false;
  }
}

const REACTION_WHY = {
  counted: 'counted',
  too_early: 'too early, not counted',
  too_late: 'too late, not counted',
  unlike_the_others: 'far from your other taps, not counted',
  too_few_counted: 'not counted (too few good taps)',
};

function showReactionResult(m) {
  if (!state.person || m.person !== state.person.id || state.screen !== 'reaction') return;
  reaction.phase = 'done';
  $('reaction-target').hidden = true;
  const counted = m.kept.filter(Boolean).length;
  $('reaction-title').textContent = 'What we measured';
  $('reaction-text').textContent = m.valid ? 'Thank you — that is all.' : '';
  $('reaction-summary').textContent = m.valid
    ? `Your reaction time: ${seconds(m.reaction_time_s)} (${counted} of ${m.taps_s.length} taps counted)`
    : m.message;
  const list = $('reaction-taps');
  list.replaceChildren();
  m.taps_s.forEach((t, i) => {
    const li = document.createElement('li');
    const what = REACTION_WHY[m.why[i]] || (m.kept[i] ? 'counted' : 'not counted');
    li.textContent = t < 0 ? `before green: ${what}` : `${seconds(t)}: ${what}`;
    if (!m.kept[i]) li.className = 'dropped';
    list.append(li);
  });
  $('reaction-result').hidden = false;
  $('reaction-again').hidden = false;
  if (m.valid) {
    state.person.reaction_time_s = m.reaction_time_s;
    renderReactionTime();
  }
}

// What every browser on the page may see, paired or not: the robot's state as the daemon last
// reported it (never a state the companion has not seen).
const MODES = ['is switched off', 'is starting its motors', 'is waiting', 'is coming',
  'is slowing down', 'has stopped', 'was stopped and waits to be released', 'has a fault and waits for help'];
function describeRobot(m) {
  if (!m.base_seen || !m.base) return "The robot's state is not known yet.";
  const what = MODES[m.base.mode] || 'is in an unknown state';
  const d = Number(m.base.person_distance);
  const where = Number.isFinite(d) && d > 0 ? `, ${d.toFixed(1)} m from you` : '';
  return `The robot ${what}${where}.`;
}

function svg(tag, attrs) {
  const el = document.createElementNS('http://www.w3.org/2000/svg', tag);
  for (const [k, v] of Object.entries(attrs)) el.setAttribute(k, v);
  return el;
}

// World (x forward, y left) to the map: person in the middle, y up on screen.
function drawMap(m) {
  if (!m.base_seen || !m.base) return;
  const px = m.person.x, py = m.person.y;
  const to = (x, y) => [x - px, -(y - py)];
  const room = $('map-room');
  room.replaceChildren();
  if (m.room.length >= 3) {
    room.append(svg('polygon', { class: 'room', points: m.room.map(([x, y]) => to(x, y).join(',')).join(' ') }));
  }
  const [rx, ry] = to(m.base.x, m.base.y);
  $('map-person').setAttribute('cx', 0);
  $('map-person').setAttribute('cy', 0);
  $('map-robot').setAttribute('cx', rx.toFixed(3));
  $('map-robot').setAttribute('cy', ry.toFixed(3));
  placeParcel(rx, ry);
}

// The household object rides on the robot (drawn on its back, toward the viewer).
function placeParcel(rx, ry) {
  $('map-parcel').setAttribute('x', (rx - 0.09).toFixed(3));
  $('map-parcel').setAttribute('y', (ry - 0.09).toFixed(3));
}

// A point at distance d on the bearing (CCW from the person's facing) on the map, where the
// person is in the middle facing up.
function onMap(d, bearingDeg) {
  const b = bearingDeg * Math.PI / 180;
  return [-d * Math.sin(b), -d * Math.cos(b)];
}

// The virtual robot at distance d on the bearing, with the object on it once it has it.
function drawVirtual(d, bearingDeg, carrying = true) {
  const [x, y] = onMap(d, bearingDeg);
  $('map-room').replaceChildren();
  $('map-person').setAttribute('cx', 0);
  $('map-person').setAttribute('cy', 0);
  $('map-robot').setAttribute('cx', x.toFixed(3));
  $('map-robot').setAttribute('cy', y.toFixed(3));
  if (carrying) placeParcel(x, y);
}

function polar(profile) {
  return profile.map((r, k) => {
    const t = k * 10 * Math.PI / 180;
    return `${(-r * Math.sin(t)).toFixed(3)},${(-r * Math.cos(t)).toFixed(3)}`;
  }).join(' ');
}

function drawComfort(m) {
  $('comfort-general').setAttribute('points', m.general.length ? polar(m.general) : '');
  $('comfort-person').setAttribute('points', m.person.length ? polar(m.person) : '');
  const front = m.person.length ? m.person[0] : null;
  $('comfort-text').textContent = front != null
    ? `In front of you the robot stops at ${(front * 100).toFixed(0)} cm` +
      (m.general.length ? ` (everyone: ${(m.general[0] * 100).toFixed(0)} cm).` : '.')
    : 'The robot has no model of your own yet: it keeps the distance most people like (the ' +
      'dashed line). "Learn from my stops" makes one.';
  show('comfort');
}

// Camera AR (ar.js) for the virtual condition, where the browser offers it with the page kept
// over the camera; elsewhere the button stays hidden and the 2D/3D views are the view.
function updateAr() {
  const running = ProxbaseAr.running();
  const virtualChosen = document.querySelector('input[name=condition]:checked').value === 'virtual';
  $('activity-ar').hidden = !(state.arSupported && (state.condition === 'virtual' || running));
  $('setup-ar').hidden = !(state.arSupported && (virtualChosen || running));
  for (const b of [$('activity-ar'), $('setup-ar')]) {
    b.textContent = running ? 'Leave the camera view' : 'See it in my room (camera)';
  }
  const status = ProxbaseAr.describe();
  $('ar-status').hidden = !status;
  $('ar-status').textContent = status || '';
  $('app').classList.toggle('ar', running);
}

async function toggleAr() {
  if (ProxbaseAr.running()) {
    ProxbaseAr.end();
    return;
  }
  try {
    await ProxbaseAr.start($('app'), { onStop: sendStop, onEnd: updateAr, onChange: updateAr });
  } catch (e) {
    $('ar-status').hidden = false;
    $('ar-status').textContent = `The camera view could not start (${e.message}). The map shows the robot.`;
    return;
  }
  updateAr();
}

function sendStop() {
  // Never refused: sent whatever screen, paired or not.
  if (!send({ type: 'stop' })) setLink('Not connected — the robot did NOT get the Stop!', 'bad');
}

function buildSus() {
  const form = $('sus-form');
  SUS_ITEMS.forEach((text, i) => {
    const fs = document.createElement('fieldset');
    fs.className = 'sus-item';
    const legend = document.createElement('legend');
    legend.textContent = `${i + 1}. ${text}`;
    const scale = document.createElement('div');
    scale.className = 'scale';
    for (let v = 1; v <= 5; ++v) {
      const label = document.createElement('label');
      const input = document.createElement('input');
      input.type = 'radio';
      input.name = `sus${i}`;
      input.value = v;
      input.required = true;
      label.append(input, ` ${v}`);
      scale.append(label);
    }
    fs.append(legend, scale);
    form.append(fs);
  });
  const submit = document.createElement('button');
  submit.type = 'submit';
  submit.className = 'primary';
  submit.textContent = 'Send';
  form.append(submit);
  onSubmit(form, () => {
    const answers = SUS_ITEMS.map((_, i) => Number(new FormData(form).get(`sus${i}`)));
    if (answers.some((a) => !(a >= 1 && a <= 5))) {
      $('sus-result').textContent = 'Please choose a number for every sentence.';
      return;
    }
    send({ type: 'sus', person: state.person.id, answers });
  });
}

function init() {
  onTap($('stop'), sendStop);
  onSubmit($('pair-form'), () => {
    send({ type: 'pair', code: $('pair-code').value.trim(), device: navigator.userAgent.slice(0, 60) });
  });
  onSubmit($('person-form'), () => {
    send({ type: 'add_person', name: $('person-name').value.trim() });
    $('person-name').value = '';
  });
  onTap($('setup-start'), () => {
    const condition = document.querySelector('input[name=condition]:checked').value;
    const sent = send({ type: 'start_session', person: state.person.id, condition,
      trials: Number($('setup-trials').value), sampler: document.querySelector('input[name="sampler"]:checked').value, token: state.token });
    if (!sent) {
      setLink('Not connected to the robot — the session did not start. Try again in a moment.', 'bad');
      return;
    }
    state.condition = condition;
    state.sessionRunning = true;
    $('activity-progress').textContent = 'Getting ready';
    $('activity-text').textContent = 'The robot is getting ready.';
    show('activity');
  });
  onTap($('setup-back'), () => { state.person = null; show('people'); });
  onTap($('setup-comfort'), () => send({ type: 'comfort', person: state.person.id }));
  onTap($('release'), () => send({ type: 'reset' }));
  onTap($('setup-sus'), () => { $('sus-result').textContent = ''; show('sus'); });
  onTap($('setup-reaction'), reactionOpen);
  onTap($('reaction-again'), reactionOpen);
  onTap($('reaction-back'), () => { show('setup'); window.scrollTo(0, 0); });
  // The target: its own handler, for the pointerdown's timeStamp (and Enter or Space).
  const target = $('reaction-target');
  target.addEventListener('pointerdown', reactionTap);
  target.addEventListener('keydown', (e) => { if ((e.key === 'Enter' || e.key === ' ') && !e.repeat) reactionTap(e); });
  target.addEventListener('click', (e) => e.preventDefault());
  onTap($('activity-cancel'), () => send({ type: 'cancel_session' }));
  // The view of the approach: from above, or in perspective from the person's chair.
  onTap($('activity-view'), () => {
    const chair = $('map').classList.toggle('chair');
    $('activity-view').setAttribute('aria-pressed', String(chair));
    $('activity-view').textContent = chair ? 'See it from above' : 'See it from my chair';
    $('map-title').textContent = chair ? 'Where the robot is, seen from your chair' : 'Where the robot is, seen from above';
  });
  // On click, not pointerdown: a browser starts an XR session only in answer to a user
  // activation, which a touch gives on its release. Not time-critical, unlike Stop. Best started
  // on the setup screen: starting the camera can hold the page for a moment, and during an
  // approach a page silent for the link timeout halts the robot (safe, but a lost trial).
  for (const b of [$('activity-ar'), $('setup-ar')]) onTap(b, toggleAr, 'click');
  for (const r of document.querySelectorAll('input[name=condition]')) r.addEventListener('change', updateAr);
  ProxbaseAr.supported().then((ok) => { state.arSupported = ok; updateAr(); });
  for (const i of [0, 1]) {
    onTap($(`answer-${i}`), () => {
      if (!state.prompt) return;
      send({ type: 'answer', prompt_id: state.prompt.prompt_id, trial_id: state.prompt.trial_id, choice: i });
      state.prompt = null;
      show('activity');
    });
  }
  onTap($('comfort-personalize'), () => send({ type: 'personalize', person: state.person.id }));
  onTap($('comfort-back'), () => show('setup'));
  onTap($('sus-back'), () => show('setup'));
  onTap($('notice-ok'), () => { send({ type: 'ack_notice' }); showNotice(''); });
  buildSus();
  setInterval(() => send({ type: 'ping' }), PING_MS);
  connect();
}

document.addEventListener('DOMContentLoaded', init);
