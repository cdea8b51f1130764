#!/usr/bin/python3
# maxspeed's limits search against its uniform retime (issue 14 item 4), per course and top
# limits, one row each (bench/results/limits.md): today's plan at 1 m/s flown (max and RMS
# error), the uniform retime's passing duration, the limits search's, their ratio, where it was
# found, its proven maxima, and the written plan flown again by simulate with the same 8 runs.
#   /usr/bin/python3 scripts/regression/maxspeed_limits.py [CONTROLLER] [BINARY] [WORKDIR]
import json, subprocess, sys, os
B = sys.argv[2] if len(sys.argv) > 2 else 'build/apps/clutterfly'
W = sys.argv[3] if len(sys.argv) > 3 else '/tmp/maxspeed-limits'
os.makedirs(W, exist_ok=True)
env = dict(os.environ, OPENBLAS_NUM_THREADS='1')
def run(args):
    p = subprocess.run([B] + args, capture_output=True, text=True, env=env)
    return p.returncode, p.stdout, p.stderr
rows = []
controller = sys.argv[1] if len(sys.argv) > 1 else 'tvlqr'
for course in ['forest', 'walls', 'poles11', 'strings']:
    rc, out, err = run(['plan', course, '--quiet', '--out', f'{W}/{course}.json'])
    assert rc == 0, err
    u_rc, u_out, _ = run(['simulate', f'{W}/{course}.json', '--runs', '8', '--json', '--quiet', '--controller', controller])
    u = json.loads(u_out)
    for top in [[], ['--max-jerk', '60'], ['--max-body-rate', '6']]:
        rc, out, err = run(['maxspeed', f'{W}/{course}.json', '--runs', '8', '--threads', '1', '--json', '--quiet',
                            '--controller', controller, '--out', f'{W}/{course}-fast.json'] + top)
        if rc not in (0, 6):
            print(course, top, rc, err); continue
        j = json.loads(out); ls = j['limits_search']
        f = None
        if os.path.exists(f'{W}/{course}-fast.json') and j['best'] != 'none':
            s_rc, s_out, _ = run(['simulate', f'{W}/{course}-fast.json', '--runs', '8', '--json', '--quiet', '--controller', controller])
            f = json.loads(s_out)
            os.remove(f'{W}/{course}-fast.json')
        pr = ls.get('proven', {})
        print('| %s | %s | %.3f (%.1f mm, %.1f mm) | %.3f | %s | %s | %s | %s | %s |' % (
            course, ' '.join(top) or 'thrust envelope only',
            u['duration_s'] if 'duration_s' in u else float('nan'), 1e3*u['worst_max_error_m'], 1e3*u['worst_rms_error_m'],
            j['duration_s'],
            ('%.3f' % ls['duration_s']) if ls.get('found') else 'none',
            ('%.2f' % ls['duration_over_uniform']) if 'duration_over_uniform' in ls else '-',
            ('x%.3f, %d cand.' % (ls['scale'], len(ls['candidates']))) if ls.get('found') else '%d cand.' % len(ls['candidates']),
            ('%.2f m/s, %.1f m/s^2, thrust %.2f-%.2f, jerk %.0f m/s^3, rate %.1f rad/s' % (pr['max_speed_m_s'], pr['max_acceleration_m_s2'], pr['min_thrust_m_s2'], pr['max_thrust_m_s2'], pr['max_jerk_m_s3'], pr['max_body_rate_rad_s'] or float('inf'))) if pr else '-',
            ('%s: max %.1f mm, RMS %.1f mm, sat %.3f s' % (j['best'], 1e3*f['worst_max_error_m'], 1e3*f['worst_rms_error_m'], f['worst_saturation_time_s'])) if f else '-'), flush=True)
