/**
 * Every user-visible string of the cockpit, in English and French.
 *
 * No DOM: the view calls `translate` and sets `lang` from `defaultLanguage`.
 * Placeholders are written `{name}` and must appear in both languages
 * (test/i18n.test.ts checks completeness and placeholders).
 */

export const LANGUAGES = ['en', 'fr'] as const;
export type Lang = (typeof LANGUAGES)[number];

export const STRINGS = {
  'app.title': { en: 'Geeros digital twin', fr: 'Jumeau numérique Geeros' },
  'app.cockpit': { en: 'cockpit', fr: 'poste de pilotage' },
  'app.server': { en: 'server {version}', fr: 'serveur {version}' },
  'conn.connected': { en: 'Connected', fr: 'Connecté' },
  'conn.connecting': { en: 'Connecting…', fr: 'Connexion…' },
  'conn.disconnected': { en: 'Disconnected, retrying in {seconds} s', fr: 'Déconnecté, nouvel essai dans {seconds} s' },
  'lang.label': { en: 'Language', fr: 'Langue' },
  'lang.switch': { en: 'Français', fr: 'English' },
  'lang.switchTitle': { en: 'Passer en français', fr: 'Switch to English' },

  'select.controller': { en: 'Controller', fr: 'Contrôleur' },
  'select.preset': { en: 'Parameters', fr: 'Paramètres' },
  'select.scenario': { en: 'Scenario', fr: 'Scénario' },
  'select.scenarioNone': { en: '(choose)', fr: '(choisir)' },
  'select.program': { en: 'Program', fr: 'Programme' },
  'section.program': { en: 'Program controls', fr: 'Commandes du programme' },
  'program.maker': { en: 'the robot’s {file}: {summary}', fr: '{file} du robot : {summary}' },
  'status.control': { en: 'Control running', fr: 'Commande en marche' },
  'status.startup': { en: 'Start-up wait (5 s)', fr: 'Attente de démarrage (5 s)' },

  'section.commands': { en: 'Commands', fr: 'Commandes' },
  'section.gains': { en: 'Gain multipliers', fr: 'Multiplicateurs de gain' },
  'section.status': { en: 'Status', fr: 'État' },
  'section.drive': { en: 'Drive', fr: 'Conduite' },
  'section.plots': { en: 'Live plots (last 10 s)', fr: 'Courbes en direct (10 dernières s)' },

  'btn.start': { en: 'Start (lift)', fr: 'Démarrer (relever)' },
  'btn.startTitle': {
    en: 'Lift the robot past vertical: control starts',
    fr: 'Relever le robot au-delà de la verticale : la commande démarre',
  },
  'btn.pushForward': { en: 'Push forward', fr: 'Pousser en avant' },
  'btn.pushBack': { en: 'Push back', fr: 'Pousser en arrière' },
  'btn.pushTitle': { en: '{force} N for {duration} s at the body top', fr: '{force} N pendant {duration} s en haut du corps' },
  'btn.reset': { en: 'Reset', fr: 'Réinitialiser' },
  'btn.pause': { en: 'Pause', fr: 'Pause' },
  'btn.resume': { en: 'Resume', fr: 'Reprendre' },
  'btn.record': { en: 'Record CSV', fr: 'Enregistrer (CSV)' },
  'btn.stopRecord': { en: 'Stop recording', fr: 'Arrêter l’enregistrement' },
  'btn.resetGains': { en: 'All to 1', fr: 'Tout à 1' },

  'gain.Kp2': { en: 'speed, proportional', fr: 'vitesse, proportionnel' },
  'gain.Ki2': { en: 'speed, integral', fr: 'vitesse, intégral' },
  'gain.Kpxi2': { en: 'yaw rate, proportional', fr: 'rotation, proportionnel' },
  'gain.Kixi2': { en: 'yaw rate, integral', fr: 'rotation, intégral' },

  'status.time': { en: 'Simulated time', fr: 'Temps simulé' },
  'status.ticks': { en: 'Control periods', fr: 'Périodes de commande' },
  'status.missed': { en: 'Missed deadlines', fr: 'Échéances manquées' },
  'status.speed': { en: 'Speed', fr: 'Vitesse' },
  'status.tilt': { en: 'Tilt', fr: 'Inclinaison' },
  'status.yawRate': { en: 'Yaw rate (> 0 right)', fr: 'Vitesse de rotation (> 0 à droite)' },
  'status.position': { en: 'Position', fr: 'Position' },
  'status.running': { en: 'Balancing', fr: 'En équilibre' },
  'status.idle': { en: 'Control off', fr: 'Commande arrêtée' },
  'status.fallen': { en: 'Fallen', fr: 'Tombé' },
  'status.paused': { en: 'Paused', fr: 'En pause' },
  'status.replaying': { en: 'Replaying', fr: 'Relecture' },
  'status.recording': { en: 'Recording', fr: 'Enregistrement' },
  'status.noState': { en: 'Waiting for the twin…', fr: 'En attente du jumeau…' },

  'drive.help': {
    en: 'Arrow keys, this joypad or a gamepad (left stick)',
    fr: 'Flèches du clavier, ce joypad ou une manette (stick gauche)',
  },
  'drive.setpoint': { en: 'Set-point', fr: 'Consigne' },
  'drive.gamepad': { en: 'Gamepad: {name}', fr: 'Manette : {name}' },
  'drive.noGamepad': { en: 'No gamepad', fr: 'Pas de manette' },

  'plot.tilt': { en: 'Tilt (deg)', fr: 'Inclinaison (deg)' },
  'plot.speed': { en: 'Speed (cm/s)', fr: 'Vitesse (cm/s)' },
  'plot.yaw': { en: 'Yaw rate (deg/s, > 0 right, as /ws)', fr: 'Vitesse de rotation (deg/s, > 0 à droite, comme /ws)' },
  'plot.voltage': { en: 'Motor voltages (V)', fr: 'Tensions moteurs (V)' },
  'plot.time': { en: 'time (s)', fr: 'temps (s)' },
  'series.theta': { en: 'tilt θ', fr: 'inclinaison θ' },
  'series.theta_est': { en: 'estimate', fr: 'estimation' },
  'series.v_m': { en: 'speed', fr: 'vitesse' },
  'series.vref': { en: 'set-point', fr: 'consigne' },
  'series.xi': { en: 'yaw rate ξ', fr: 'rotation ξ' },
  'series.xiref': { en: 'set-point', fr: 'consigne' },
  'series.V_RD': { en: 'right V_RD', fr: 'droit V_RD' },
  'series.V_RG': { en: 'left V_RG', fr: 'gauche V_RG' },

  'msg.ack': { en: 'Done: {request}', fr: 'Fait : {request}' },
  'msg.recording': { en: 'Recording to {path}', fr: 'Enregistrement dans {path}' },
  'msg.error': { en: 'Server refused: {message}', fr: 'Refusé par le serveur : {message}' },
  'msg.invalid': { en: 'Ignored an invalid server message ({error})', fr: 'Message du serveur invalide ignoré ({error})' },
  'msg.event': { en: 'Event at t = {t} s: {name}', fr: 'Événement à t = {t} s : {name}' },
  'event.start': { en: 'control started', fr: 'commande démarrée' },
  'event.fall': { en: 'the robot fell', fr: 'le robot est tombé' },
  'event.reset': { en: 'reset', fr: 'réinitialisation' },
  'event.pause': { en: 'paused', fr: 'pause' },
  'event.resume': { en: 'resumed', fr: 'reprise' },
  'event.replay_end': { en: 'end of replay', fr: 'fin de la relecture' },

  'view.noWebgl': {
    en: '3D view unavailable: this browser has no WebGL',
    fr: 'Vue 3D indisponible : ce navigateur n’a pas WebGL',
  },
  'view.label': { en: '3D view of the robot', fr: 'Vue 3D du robot' },
} as const satisfies Record<string, Record<Lang, string>>;

export type StringKey = keyof typeof STRINGS;

export function isStringKey(key: string): key is StringKey {
  return Object.prototype.hasOwnProperty.call(STRINGS, key);
}

/** French when the browser's language is French, English otherwise. */
export function defaultLanguage(navigatorLanguage: string | undefined | null): Lang {
  return typeof navigatorLanguage === 'string' && navigatorLanguage.toLowerCase().startsWith('fr') ? 'fr' : 'en';
}

/** The string `key` in `lang`, with `{name}` placeholders filled from `params`. */
export function translate(lang: Lang, key: StringKey, params: Record<string, string | number> = {}): string {
  const template: string = STRINGS[key][lang];
  return template.replace(/\{(\w+)\}/g, (whole, name: string) =>
    Object.prototype.hasOwnProperty.call(params, name) ? String(params[name]) : whole,
  );
}

/** The `{name}` placeholders of a template, sorted. */
export function placeholders(template: string): string[] {
  return [...template.matchAll(/\{(\w+)\}/g)].map((m) => m[1] as string).sort();
}
