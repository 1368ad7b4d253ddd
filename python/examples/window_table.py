#!/usr/bin/env python3
# The transplanting window's figures of docs/validation.md from a run's two topics, exported by
#   soilbin replay LOG --topic /soil_resistance --csv SR.csv
#   soilbin replay LOG --topic /mechanism/state --csv MS.csv
# Usage: python3 python/examples/window_table.py SR.csv MS.csv   (carrier angles in degrees, 200–345°)
import csv, sys, math
def load(p):
    return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(open(p))]
sr = load(sys.argv[1]); ms = load(sys.argv[2])
def peak(rows, f, lo, hi, absv=False):
    c = [r for r in rows if lo <= r['carrier_angle_deg'] <= hi]
    r = max(c, key=lambda r: abs(r[f]) if absv else r[f])
    return r[f], r['carrier_angle_deg']
def low(rows, f, lo, hi):
    c = [r for r in rows if lo <= r['carrier_angle_deg'] <= hi]
    r = min(c, key=lambda r: r[f]); return r[f], r['carrier_angle_deg']
mag = lambda r: math.sqrt(r['fx_n']**2 + r['fy_n']**2 + r['fz_n']**2)
on = [r['carrier_angle_deg'] for r in sr if mag(r) > 1.0]
print(f"soil contact {on[0]:.1f} … {on[-1]:.1f}")
print("Fy peak %.1f N at %.1f" % peak(sr, 'fy_n', 200, 345))
# reversal: 15-sample running mean of fy crosses zero after the Fy peak
fy = [r['fy_n'] for r in sr]; ang = [r['carrier_angle_deg'] for r in sr]
m = [sum(fy[max(0, k-7):k+8]) / len(fy[max(0, k-7):k+8]) for k in range(len(fy))]
kp = max(range(len(fy)), key=lambda k: fy[k])
rev = next((ang[k] for k in range(kp, len(m)) if m[k] < 0), None)
print(f"Fy reversal {rev:.1f}")
print("Fx peak to 306: %.1f N at %.1f" % peak(sr, 'fx_n', 200, 306))
print("Fx peak 306-330: %.1f N at %.1f" % peak(sr, 'fx_n', 306, 330))
mean = lambda rows, f, lo, hi: (lambda c: sum(c)/len(c))([r[f] for r in rows if lo <= r['carrier_angle_deg'] <= hi])
print("mean Fx 300-306 %.1f / 309-315 %.1f" % (mean(sr, 'fx_n', 300, 306), mean(sr, 'fx_n', 309, 315)))
print("torque about B peak to 306: %.2f N m at %.1f" % peak(sr, 'torque_nm', 200, 306))
print("torque com to 306: %.1f at %.1f" % peak(sr, 'torque_com_nm', 200, 306, True))
print("Fy min %.1f N at %.1f" % low(sr, 'fy_n', 200, 345))
print("drive torque peak to 306 %.2f at %.1f; overall %.2f at %.1f" % (peak(ms, 'drive_torque_nm', 200, 306, True) + peak(ms, 'drive_torque_nm', 200, 345, True)))
sup = [(math.sqrt(r['support_n_x']**2 + r['support_n_y']**2 + r['support_n_z']**2), r['carrier_angle_deg']) for r in ms if 200 <= r['carrier_angle_deg'] <= 345]
print("support reaction peak %.1f N at %.1f" % max(sup))
