function mss_ship_reference(ship, mss_dir, out_file, mss_version)
% MSS_SHIP_REFERENCE  Reference manoeuvres of an MSS ship model for coursekeeper's tests.
%
%   mss_ship_reference(ship, mss_dir, out_file)
%   mss_ship_reference(ship, mss_dir, out_file, mss_version)
%
% Runs one ship model of a Marine Systems Simulator checkout (github:cybergalactic/MSS; not
% part of this repository) unchanged through a turning circle and zig-zags, and writes the
% trajectories (decimated) and the manoeuvre measures (from every step) with the
% assumptions as metadata to a JSON file that tests/ship/test_mss_ships.py reads (it needs
% no Octave). See tools/octave/README.md.
%
%   ship        : 'mariner' (mariner.m), 'container' (container.m) or 'tanker' (tanker.m)
%   mss_dir     : path of the MSS checkout (the model is looked up in CRAFT/SHIP/models/,
%                 then VESSELS/, then mss_dir itself)
%   out_file    : the JSON file to write (tests/ship/data/<ship>_octave.json)
%   mss_version : optional text recorded as the MSS version (by default
%                 `git -C mss_dir rev-parse HEAD`, or 'unknown')
%
% Each model is used as MSS ships it, [xdot, U] = model(x, ui, ...), with its own steering
% gear and (container, tanker) its own propeller shaft; see ship_setup below for the
% states, inputs and conventions of each. Integration: classical RK4 written here, fixed
% step H, the inputs held over each step (a zig-zag switches at the start of a step, from
% the state there). MSS's own turncircle.m and zigzag.m integrate by Euler and switch on
% rounded values; they are not used.

if nargin < 4
  mss_version = '';
end
if isempty(mss_version)
  [status, text] = system(sprintf('git -C "%s" rev-parse HEAD 2>/dev/null', mss_dir));
  if status == 0
    mss_version = strtrim(text);
  else
    mss_version = 'unknown';
  end
end
setup = ship_setup(ship);
candidates = {fullfile(mss_dir, 'CRAFT', 'SHIP', 'models'), fullfile(mss_dir, 'VESSELS'), mss_dir};
model_file = '';
for i = 1:numel(candidates)
  if exist(fullfile(candidates{i}, [setup.model '.m']), 'file')
    model_file = fullfile(candidates{i}, [setup.model '.m']);
    addpath(candidates{i});
    break
  end
end
if isempty(model_file)
  error('mss_ship_reference: no %s.m under %s', setup.model, mss_dir);
end

fid = fopen(out_file, 'w');
if fid < 0
  error('mss_ship_reference: cannot write %s', out_file);
end
meta = struct();
meta.source = sprintf('MSS %s.m (github:cybergalactic/MSS), run unchanged in GNU Octave', ...
                      setup.model);
meta.mss_version = mss_version;
meta.model_sha256 = hash('sha256', fileread(model_file));
meta.octave_version = OCTAVE_VERSION;
meta.generator = 'tools/octave/mss_ship_reference.m';
meta.call = setup.call;
meta.states = setup.states;
meta.units = setup.units;
meta.integrator = sprintf(['classical RK4, fixed step %g s, the inputs held over ' ...
                           'the step; states stored every %d steps (%g s)'], setup.H, ...
                          setup.every, setup.every * setup.H);
meta.step_s = setup.H;
meta.store_every = setup.every;
meta.initial_state = setup.x0';
meta.conventions = setup.conventions;
meta.turn_sign = setup.turn_sign;
meta.rules = struct( ...
  'turn', 'rudder order +rudder_deg from t = 0', ...
  'zigzag', ['rudder order +rudder_deg from t = 0; at the start of each step, with ' ...
             'side = turn_sign sign(order) (+1 while the order turns the ship to ' ...
             'starboard), if side psi >= switch_deg and side r > 0 the order reverses'], ...
  'advance_transfer', ['north and east position where |psi| first reaches 90 deg, ' ...
                       'linear interpolation between steps'], ...
  'tactical_diameter', 'east position where |psi| first reaches 180 deg, interpolated', ...
  'steady', 'speed sqrt(u^2 + v^2) (u the surge speed) and yaw rate at the last step', ...
  'overshoots', ['after each order reversal, the largest heading excursion beyond the ' ...
                 'switching heading before the next reversal (deg); the last, unfinished ' ...
                 'half-cycle is dropped']);
fprintf(fid, '{"meta": %s,\n', jsonencode(meta));

for k = 1:numel(setup.runs)
  run = setup.runs{k};
  [T, X, UI] = simulate(setup, run);
  keep = 1:setup.every:numel(T);
  m = measures(setup, run, T, X, UI);
  fprintf(fid, '"%s": {"spec": %s, "measures": %s,\n', run.name, jsonencode(run), ...
          jsonencode(m));
  write_column(fid, 't', T(keep), '%.6g', false);
  for j = 1:numel(setup.states)
    write_column(fid, setup.states{j}, X(keep, j), '%.10g', false);
  end
  write_column(fid, 'order', UI(keep), '%.10g', true);
  if k < numel(setup.runs)
    fprintf(fid, '},\n');
  else
    fprintf(fid, '}\n');
  end
  printf('%s: %s\n', run.name, jsonencode(m));
end
fprintf(fid, '}\n');
fclose(fid);
printf('wrote %s\n', out_file);
end

function s = ship_setup(ship)
% States, inputs, initial state and manoeuvres of each model.
turn = @(name, deg, dur) struct('name', name, 'kind', 'turn', 'rudder_deg', deg, ...
                                'switch_deg', 0, 'duration_s', dur, 'depth_m', 0);
zz = @(name, deg, sw, dur) struct('name', name, 'kind', 'zigzag', 'rudder_deg', deg, ...
                                  'switch_deg', sw, 'duration_s', dur, 'depth_m', 0);
s = struct('H', 0.05, 'every', 20);
switch ship
  case 'mariner'
    U0 = 7.7175;                                   % 15 kn, mariner.m's default
    s.model = 'mariner';
    s.call = ['[xdot, U] = mariner(x, ui, U0), x = [u v r x y psi delta] (u the surge ' ...
              'perturbation about U0 = 7.7175 m/s), ui the commanded rudder'];
    s.states = {'u', 'v', 'r', 'x', 'y', 'psi', 'delta'};
    s.units = struct('u', 'm/s', 'v', 'm/s', 'r', 'rad/s', 'x', 'm', 'y', 'm', ...
                     'psi', 'rad', 'delta', 'rad', 'order', 'rad');
    s.x0 = zeros(7, 1);
    s.f = @(x, ui, run) mariner(x, ui, U0);
    s.speed = @(x) sqrt((U0 + x(1))^2 + x(2)^2);
    s.turn_sign = 1;
    s.conventions = ['mariner.m: delta_c = -ui, so a positive order ui gives a positive ' ...
                     '(starboard) yaw rate; the stored delta is the state (the actual ' ...
                     'rudder, of the opposite sign to ui)'];
    s.runs = {turn('turning35', 35, 700), zz('zigzag10', 10, 10, 600), ...
              zz('zigzag20', 20, 20, 600)};
  case 'container'
    s.model = 'container';
    s.call = ['[xdot, U] = container(x, [ui n_c]), x = [u v r x y psi p phi delta n] ' ...
              '(n the shaft speed in rpm), ui the commanded rudder, n_c = 70 rpm'];
    s.states = {'u', 'v', 'r', 'x', 'y', 'psi', 'p', 'phi', 'delta', 'n'};
    s.units = struct('u', 'm/s', 'v', 'm/s', 'r', 'rad/s', 'x', 'm', 'y', 'm', ...
                     'psi', 'rad', 'p', 'rad/s', 'phi', 'rad', 'delta', 'rad', ...
                     'n', 'rpm', 'order', 'rad');
    s.x0 = [7; 0; 0; 0; 0; 0; 0; 0; 0; 70];        % SIMcontainer.m's start
    s.f = @(x, ui, run) container(x, [ui 70]);
    s.speed = @(x) sqrt(x(1)^2 + x(2)^2);
    s.turn_sign = 1;
    s.conventions = ['container.m: a positive rudder (order and state) gives a positive ' ...
                     '(starboard) yaw rate; its rudder limit is 10 deg'];
    s.runs = {turn('turning10', 10, 900), zz('zigzag10', 10, 10, 700), ...
              zz('zigzag5', 5, 5, 700)};
  case 'tanker'
    s.model = 'tanker';
    s.call = ['[xdot, U] = tanker(x, [ui n_c h]), x = [u v r x y psi delta n] (n the ' ...
              'shaft speed in rpm), ui the commanded rudder, n_c = 70 rpm, h the depth'];
    s.states = {'u', 'v', 'r', 'x', 'y', 'psi', 'delta', 'n'};
    s.units = struct('u', 'm/s', 'v', 'm/s', 'r', 'rad/s', 'x', 'm', 'y', 'm', ...
                     'psi', 'rad', 'delta', 'rad', 'n', 'rpm', 'order', 'rad');
    s.x0 = [7; 0; 0; 0; 0; 0; 0; 60];              % SIMtanker.m's start
    s.f = @(x, ui, run) tanker(x, [ui 70 run.depth_m]);
    s.speed = @(x) sqrt(x(1)^2 + x(2)^2);
    s.turn_sign = -1;
    s.conventions = ['tanker.m: a positive rudder (order and state) gives a negative ' ...
                     '(port) yaw rate; its rudder limit is 10 deg, its rate 2.33 deg/s'];
    deep = turn('turning10_deep', 10, 1000); deep.depth_m = 100;
    shallow = turn('turning10_shallow', 10, 1800); shallow.depth_m = 25;
    zdeep = zz('zigzag10_deep', 10, 10, 1000); zdeep.depth_m = 100;
    s.runs = {deep, shallow, zdeep};
  otherwise
    error('mss_ship_reference: unknown ship %s (mariner, container, tanker)', ship);
end
end

function [T, X, UI] = simulate(setup, run)
% Every step of one manoeuvre: times, states (rows) and the rudder order held over each.
H = setup.H;
n = round(run.duration_s / H);
T = (0:n)' * H;
X = zeros(n + 1, numel(setup.x0));
UI = zeros(n + 1, 1);
x = setup.x0;
ui = deg2rad(run.rudder_deg);
for k = 0:n
  if strcmp(run.kind, 'zigzag')
    side = setup.turn_sign * sign(ui);   % +1 while the order turns the ship to starboard
    if side * rad2deg(x(6)) >= run.switch_deg && side * x(3) > 0
      ui = -ui;
    end
  end
  X(k + 1, :) = x';
  UI(k + 1) = ui;
  if k == n
    break
  end
  k1 = setup.f(x, ui, run);
  k2 = setup.f(x + 0.5 * H * k1, ui, run);
  k3 = setup.f(x + 0.5 * H * k2, ui, run);
  k4 = setup.f(x + H * k3, ui, run);
  x = x + H / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
end
end

function m = measures(setup, run, T, X, UI)
% The manoeuvre's measures from every step (see meta.rules).
m = struct();
psi = X(:, 6);
if strcmp(run.kind, 'turn')
  m.advance_m = at_heading(abs(psi), pi / 2, X(:, 4));
  m.transfer_m = at_heading(abs(psi), pi / 2, X(:, 5));
  m.tactical_diameter_m = at_heading(abs(psi), pi, X(:, 5));
  m.steady_speed_m_s = setup.speed(X(end, :)');
  m.steady_yaw_rate_rad_s = X(end, 3);
else
  sw = deg2rad(run.switch_deg);
  flips = find(diff(UI) ~= 0) + 1;     % first sample of each new order
  over = [];
  for i = 1:numel(flips) - 1
    seg = psi(flips(i):flips(i + 1) - 1);
    side = sign(psi(flips(i)));       % the heading side that triggered the reversal
    over(end + 1) = rad2deg(max(side * seg) - sw);
  end
  m.overshoots_deg = over;
  m.reversal_times_s = T(flips)';
end
end

function value = at_heading(a, level, q)
% q where a first reaches level, linearly interpolated between the two steps around it.
i = find(a >= level, 1);
if isempty(i) || i == 1
  value = NaN;
  return
end
w = (level - a(i - 1)) / (a(i) - a(i - 1));
value = q(i - 1) + w * (q(i) - q(i - 1));
end

function write_column(fid, name, values, fmt, last)
fprintf(fid, '"%s": [', name);
fprintf(fid, [fmt ','], values(1:end - 1));
if last
  fprintf(fid, [fmt ']\n'], values(end));
else
  fprintf(fid, [fmt '],\n'], values(end));
end
end
