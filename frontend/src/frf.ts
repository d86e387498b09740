// Measured frequency response files: CSV (comma, semicolon, tab or space separated), header optional, '#'
// comment lines skipped. Columns are freq_hz, mag_db, phase_deg or freq_hz, re, im. With a header the
// columns are found by name; without one the caller says which layout it is.

export type FrfLayout = "mag_phase" | "re_im";

export interface ParsedFrf {
  freqHz: number[];
  re: number[];
  im: number[];
  layout: FrfLayout;
}

const SEPARATOR = /[,;\t ]+/;

function cells(line: string): string[] {
  return line.trim().split(SEPARATOR).filter((cell) => cell !== "");
}

const isNumeric = (cell: string) => cell.trim() !== "" && Number.isFinite(Number(cell));

function findColumn(header: string[], names: string[]): number {
  return header.findIndex((cell) => names.includes(cell.toLowerCase().replace(/[\s"'()[\]]/g, "")));
}

/** Parse a measured FRF; throws an Error whose message says what is wrong and on which line. */
export function parseFrfCsv(text: string, layoutWithoutHeader: FrfLayout = "mag_phase"): ParsedFrf {
  const lines = text
    .split(/\r?\n/)
    .map((line, index) => ({ line, number: index + 1 }))
    .filter(({ line }) => line.trim() !== "" && !line.trim().startsWith("#"));
  if (lines.length === 0) throw new Error("the file has no data lines");

  let layout = layoutWithoutHeader;
  let columns = [0, 1, 2];
  const first = cells(lines[0].line);
  if (!first.every(isNumeric)) {
    const freq = findColumn(first, ["freq_hz", "freq", "frequency", "f", "frequency_hz", "hz"]);
    const mag = findColumn(first, ["mag_db", "magnitude_db", "mag", "db"]);
    const phase = findColumn(first, ["phase_deg", "phase", "deg"]);
    const re = findColumn(first, ["re", "real"]);
    const im = findColumn(first, ["im", "imag", "imaginary"]);
    if (freq < 0) throw new Error(`line ${lines[0].number}: header has no freq_hz column`);
    if (mag >= 0 && phase >= 0) {
      layout = "mag_phase";
      columns = [freq, mag, phase];
    } else if (re >= 0 && im >= 0) {
      layout = "re_im";
      columns = [freq, re, im];
    } else {
      throw new Error(`line ${lines[0].number}: header needs mag_db and phase_deg, or re and im`);
    }
    lines.shift();
  }

  const rows: [number, number, number][] = [];
  for (const { line, number } of lines) {
    const row = cells(line);
    const values = columns.map((column) => Number(row[column]));
    if (row.length < 3 || !values.every(Number.isFinite)) {
      throw new Error(`line ${number}: expected three numbers, got "${line.trim().slice(0, 60)}"`);
    }
    if (values[0] <= 0) throw new Error(`line ${number}: frequency must be positive`);
    rows.push([values[0], values[1], values[2]]);
  }
  if (rows.length < 2) throw new Error("an FRF needs at least two frequencies");
  rows.sort((a, b) => a[0] - b[0]);
  for (let i = 1; i < rows.length; i++) {
    if (rows[i][0] === rows[i - 1][0]) throw new Error(`frequency ${rows[i][0]} Hz appears twice`);
  }

  const freqHz = rows.map((row) => row[0]);
  if (layout === "re_im") {
    return { freqHz, re: rows.map((row) => row[1]), im: rows.map((row) => row[2]), layout };
  }
  const re: number[] = [];
  const im: number[] = [];
  for (const [, magDb, phaseDeg] of rows) {
    const magnitude = Math.pow(10, magDb / 20);
    const phaseRad = (phaseDeg * Math.PI) / 180;
    re.push(magnitude * Math.cos(phaseRad));
    im.push(magnitude * Math.sin(phaseRad));
  }
  return { freqHz, re, im, layout };
}
