import json, math, numpy as np
from skidsteer.model import params as P
from skidsteer.model.robot import robot_from_params_file
from skidsteer.planner import check as K
from skidsteer.planner.trajectory_files import _map_and_robot, map_terrains
plan = json.load(open('/tmp/w22r/plan.json'))
veh = P.vehicle('husky-a200'); ter = P.terrain('asphalt', vehicle=veh)
veh, ter = P.apply_params_file(veh, ter, '/tmp/w22r/robot.toml')
robot = robot_from_params_file('/tmp/w22r/robot.toml', veh, [ter])
tmap, v2, rb, notes = _map_and_robot(plan, veh, robot)
for k, seg in enumerate(plan['segments']):
    rep = K.check_plan_data({'segments':[seg], 'scenario': plan['scenario']}, 'x', v2, ter, known=map_terrains(tmap), tmap=tmap, robot=rb) if seg['length_m']>0.05 or seg['kind']=='turn-in-place' else None
    if rep: print(k, seg['kind'], round(seg['length_m'],3), seg.get('speed_mps'), seg['commanded_radius_m'], 'plan E', round(seg['energy_j'],3), 'chk E', round(rep['energy_j'],3), f"{100*(rep['energy_j']/seg['energy_j']-1):+.2f}%", 'pitch', round(seg['pitch_rad'],4))
from skidsteer.model.kinematics import commanded_wheel_speeds
from skidsteer.model.robot import steady_wheels, params_effects
from skidsteer.model.power import total_power
from skidsteer.model.steady import steady_state
seg = plan['segments'][0]
t = {x.name: x for x in tmap.terrains}['asphalt']
wl, wr = commanded_wheel_speeds(seg['speed_mps'], seg['commanded_radius_m'], v2.r, v2.B)
effects, values, _ = params_effects('/tmp/w22r/robot.toml')
L, R = steady_wheels(v2, t, np.atleast_1d(wl), np.atleast_1d(wr), pitch=0.0, effects=effects, values=values)
dur = seg['length_m']/seg['speed_mps']
print('steady_wheels', float(total_power(L.P, R.P, v2)[0])*dur, L.P, R.P, L.i, R.i)
st = steady_state(v2, t, seg['speed_mps'], np.array([seg['commanded_radius_m']]), pitch=np.array([0.0]), effects=rb.drawing_effects, values=rb.values)
print('steady_state', float(total_power(st.left.P, st.right.P, v2)[0])*dur, [e.name for e in rb.drawing_effects], rb.values)
print(seg)
from skidsteer.planner.plan import arc_model
from skidsteer.planner.maps import load_map
from skidsteer.planner.assessment import map_with_params_file, robot_for_map
tm0 = load_map('outdoor', vehicle='husky-a200')
tm1, vv, _, _ = map_with_params_file(tm0, P.vehicle('husky-a200'), '/tmp/w22r/robot.toml')
rob = robot_for_map('/tmp/w22r/robot.toml', tm1, vv)
am = arc_model(vv, tm1, rob)
k = [t.name for t in tm1.terrains].index('asphalt')
print('alpha plan', tm1.terrains[k].alpha, 'check', t.alpha, tm1.terrains[k] == t, vv == v2)
L2, R2 = am.states(np.array([k]), np.atleast_1d(wl), np.atleast_1d(wr), np.array([0.0]), exact=True)
print('arcmodel exact', L2.P, R2.P)
L3, R3 = am.states(np.array([k]), np.atleast_1d(wl), np.atleast_1d(wr), np.array([0.0]), exact=False)
print('arcmodel fast', L3.P, R3.P)
print(tm1.terrains[k]); print(t)
print('pioneer asphalt', P.terrain('asphalt', vehicle=P.vehicle('pioneer3at')))
print('husky asphalt', P.terrain('asphalt', vehicle=P.vehicle('husky-a200')))
wl2, wr2 = commanded_wheel_speeds(seg['speed_mps'], 0.3, v2.r, v2.B)
L4, R4 = am.states(np.array([k]), np.atleast_1d(wl2), np.atleast_1d(wr2), np.array([0.0]), exact=True)
print('rc=0.3', L4.P, R4.P, (L4.P+R4.P)*dur)
