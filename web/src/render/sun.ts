// The sun's position for a date, time and place: the low-precision solar coordinates of the
// Astronomical Almanac (about 0.01° in declination, 1900–2100), good enough for a sun study.
import { Vector3 } from "three";

const RAD = Math.PI / 180;

export interface SunPosition {
  /** Degrees clockwise from north (east 90). */
  azimuth: number;
  /** Degrees above the horizon (negative: below). */
  elevation: number;
}

/** Where the sun stands at `time` (an absolute instant) seen from latitude/longitude in degrees (east +). */
export function sunPosition(time: Date, latitude: number, longitude: number): SunPosition {
  const n = time.getTime() / 86_400_000 + 2440587.5 - 2451545.0; // days since J2000.0
  const meanLongitude = 280.46 + 0.9856474 * n;
  const anomaly = (357.528 + 0.9856003 * n) * RAD;
  const ecliptic = (meanLongitude + 1.915 * Math.sin(anomaly) + 0.02 * Math.sin(2 * anomaly)) * RAD;
  const obliquity = (23.439 - 0.0000004 * n) * RAD;
  const rightAscension = Math.atan2(Math.cos(obliquity) * Math.sin(ecliptic), Math.cos(ecliptic));
  const declination = Math.asin(Math.sin(obliquity) * Math.sin(ecliptic));
  const siderealDegrees = 280.46061837 + 360.98564736629 * n + longitude;
  const hourAngle = siderealDegrees * RAD - rightAscension;
  const phi = latitude * RAD;
  const elevation = Math.asin(Math.sin(phi) * Math.sin(declination) + Math.cos(phi) * Math.cos(declination) * Math.cos(hourAngle));
  const azimuth = Math.atan2(-Math.sin(hourAngle), Math.tan(declination) * Math.cos(phi) - Math.sin(phi) * Math.cos(hourAngle));
  return { azimuth: ((azimuth / RAD) % 360 + 360) % 360, elevation: elevation / RAD };
}

/** The unit vector towards the sun in a z-up frame with x east and y north. */
export function sunDirection({ azimuth, elevation }: SunPosition, out = new Vector3()): Vector3 {
  const a = azimuth * RAD, e = elevation * RAD;
  return out.set(Math.cos(e) * Math.sin(a), Math.cos(e) * Math.cos(a), Math.sin(e));
}

/** The sun's angular radius, degrees. */
export const SUN_RADIUS_DEGREES = 0.2666;
