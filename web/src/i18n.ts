/**
 * Every user-visible string of the cockpit, in English and French.
 *
 * The labels come from geeros' one message catalogue (src/geeros/i18n/catalogue.json,
 * section "web"), generated into i18n.generated.ts by `python -m geeros.i18n`: add or
 * change a label there, never here. No DOM: the view calls `translate` and sets `lang`
 * from `defaultLanguage`. Placeholders are written `{name}` and must appear in both
 * languages (test/i18n.test.ts checks completeness and placeholders).
 */

import { STRINGS } from './i18n.generated';

export const LANGUAGES = ['en', 'fr'] as const;
export type Lang = (typeof LANGUAGES)[number];

export { STRINGS };

// The generated table must hold every key in both languages.
STRINGS satisfies Record<string, Record<Lang, string>>;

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
