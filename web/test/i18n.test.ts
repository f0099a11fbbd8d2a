// Every user-visible string exists in English and French, with the same placeholders,
// and every key the page uses is defined.
import { readFileSync, readdirSync } from 'node:fs';
import { describe, expect, it } from 'vitest';
import { LANGUAGES, STRINGS, defaultLanguage, isStringKey, placeholders, translate } from '../src/i18n';

const webRoot = new URL('../', import.meta.url);

describe('i18n', () => {
  it('has every key in both languages, non-empty, with the same placeholders', () => {
    for (const [key, entry] of Object.entries(STRINGS)) {
      const texts = entry as Record<string, string>;
      expect(Object.keys(texts).sort(), key).toEqual([...LANGUAGES].sort());
      for (const lang of LANGUAGES) expect(texts[lang]?.trim().length, `${key}.${lang}`).toBeGreaterThan(0);
      expect(placeholders(texts['fr'] ?? ''), key).toEqual(placeholders(texts['en'] ?? ''));
    }
  });

  it('defines every data-i18n key used by index.html and every key used in the sources', () => {
    const html = readFileSync(new URL('index.html', webRoot), 'utf8');
    const used = [...html.matchAll(/data-i18n(?:-title|-aria)?="([^"]+)"/g)].map((m) => m[1] as string);
    expect(used.length).toBeGreaterThan(20);
    for (const key of used) expect(isStringKey(key), key).toBe(true);
    // Literal keys in tr('...') / translate(lang, '...') and StringKey fields in the sources.
    const srcDir = new URL('src/', webRoot);
    for (const file of readdirSync(srcDir)) {
      if (!file.endsWith('.ts')) continue;
      const text = readFileSync(new URL(file, srcDir), 'utf8');
      for (const m of text.matchAll(/(?:tr\(|title: |label: )'([a-z]+\.[A-Za-z_]+)'/g)) {
        expect(isStringKey(m[1] as string), `${file}: ${m[1]}`).toBe(true);
      }
    }
  });

  it('covers the dynamic keys (events and gains)', () => {
    for (const name of ['start', 'fall', 'reset', 'pause', 'resume', 'replay_end']) {
      expect(isStringKey(`event.${name}`), name).toBe(true);
    }
    for (const name of ['Kp2', 'Ki2', 'Kpxi2', 'Kixi2']) expect(isStringKey(`gain.${name}`), name).toBe(true);
  });

  it('defaults to French for French browsers only', () => {
    expect(defaultLanguage('fr')).toBe('fr');
    expect(defaultLanguage('fr-FR')).toBe('fr');
    expect(defaultLanguage('FR-ca')).toBe('fr');
    expect(defaultLanguage('en-US')).toBe('en');
    expect(defaultLanguage('de')).toBe('en');
    expect(defaultLanguage(undefined)).toBe('en');
    expect(defaultLanguage('')).toBe('en');
  });

  it('fills placeholders', () => {
    expect(translate('en', 'msg.ack', { request: 'start' })).toBe('Done: start');
    expect(translate('fr', 'conn.disconnected', { seconds: 2 })).toBe('Déconnecté, nouvel essai dans 2 s');
    expect(translate('en', 'msg.ack')).toBe('Done: {request}');
  });
});
