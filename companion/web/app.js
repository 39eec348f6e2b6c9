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
};

function show(name) {
  for (const s of document.querySelectorAll('.screen')) s.hidden = s.id !== 'screen-' + name;
  state.screen = name;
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
      showNotice(m.link_notice);
      if (!m.paired) {
        show('pair');
        const code = new URLSearchParams(location.hash.slice(1)).get('pair');
        if (code) $('pair-code').value = code;
      } else if (!m.session_running || !['activity', 'question'].includes(state.screen)) {
        renderPeople();
        show(state.person ? 'setup' : 'people');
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
    onTap(b, () => { state.person = p; $('setup-name').textContent = p.name; show('setup'); });
    li.append(b);
    list.append(li);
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
