function mariner_reference(mss_dir, out_file, mss_version)
% MARINER_REFERENCE  Reference manoeuvres of MSS mariner.m for coursekeeper's tests.
%
%   mariner_reference(mss_dir, out_file)
%   mariner_reference(mss_dir, out_file, mss_version)
%
% Runs mariner.m of a Marine Systems Simulator checkout (github:cybergalactic/MSS; not part
% of this repository) unchanged through a 35 deg turning circle and the 10/10 and 20/20
% zig-zags, and writes the trajectories (decimated) and the manoeuvre measures (from every
% step) with the assumptions as metadata to a JSON file that tests/ship/test_mariner.py
% reads (it needs no Octave). See tools/octave/README.md.
%
%   mss_dir     : path of the MSS checkout (mariner.m is looked up in CRAFT/SHIP/models/,
%                 then VESSELS/, then mss_dir itself)
%   out_file    : the JSON file to write (tests/ship/data/mariner_octave.json)
%   mss_version : optional text recorded as the MSS version (by default
%                 `git -C mss_dir rev-parse HEAD`, or 'unknown')
%
% The model is used as MSS ships it: [xdot, U] = mariner(x, ui, U0) with
% x = [u v r x y psi delta]' (surge perturbation about U0, sway, yaw rate, north, east,
% heading, actual rudder; SI and rad) and ui the commanded rudder, rad (mariner.m turns
% it into delta_c = -ui, so that a positive ui turns the ship to starboard). Its steering
% gear is its own (40 deg, 5 deg/s, a 1 s lag). Integration: classical RK4 written here,
% fixed step H, the rudder order held over each step (a zig-zag switches at the start of a
% step, from the state there). mss's own turncircle.m and zigzag.m integrate by Euler and
% switch on rounded values; they are not used.

if nargin < 3 || isempty(mss_version)
  [status, text] = system(sprintf('git -C "%s" rev-parse HEAD 2>/dev/null', mss_dir));
  if status == 0
    mss_version = strtrim(text);
  else
    mss_version = 'unknown';
  end
end
candidates = {fullfile(mss_dir, 'CRAFT', 'SHIP', 'models'), fullfile(mss_dir, 'VESSELS'), mss_dir};
model_file = '';
for i = 1:numel(candidates)
  if exist(fullfile(candidates{i}, 'mariner.m'), 'file')
    model_file = fullfile(candidates{i}, 'mariner.m');
    addpath(candidates{i});
    break
  end
end
if isempty(model_file)
  error('mariner_reference: no mariner.m under %s', mss_dir);
end

H = 0.05;            % RK4 step, s
EVERY = 20;          % store every 20th step (1 s)
U0 = 7.7175;         % nominal speed, m/s (15 kn, mariner.m's default)

runs = { ...
  struct('name', 'turning35', 'kind', 'turn', 'rudder_deg', 35, 'switch_deg', 0, ...
         'duration_s', 700), ...
  struct('name', 'zigzag10', 'kind', 'zigzag', 'rudder_deg', 10, 'switch_deg', 10, ...
         'duration_s', 600), ...
  struct('name', 'zigzag20', 'kind', 'zigzag', 'rudder_deg', 20, 'switch_deg', 20, ...
         'duration_s', 600)};

fid = fopen(out_file, 'w');
if fid < 0
  error('mariner_reference: cannot write %s', out_file);
end
meta = struct();
meta.source = 'MSS mariner.m (github:cybergalactic/MSS), run unchanged in GNU Octave';
meta.mss_version = mss_version;
meta.mariner_sha256 = hash('sha256', fileread(model_file));
meta.octave_version = OCTAVE_VERSION;
meta.generator = 'tools/octave/mariner_reference.m';
meta.call = ['[xdot, U] = mariner(x, ui, U0), x = [u v r x y psi delta] ' ...
             '(u the surge perturbation about U0), ui the commanded rudder'];
meta.units = struct('t', 's', 'u', 'm/s', 'v', 'm/s', 'r', 'rad/s', 'x', 'm', 'y', 'm', ...
                    'psi', 'rad', 'delta', 'rad', 'ui', 'rad');
meta.integrator = sprintf(['classical RK4, fixed step %g s, the rudder order held over ' ...
                           'the step; states stored every %d steps (%g s)'], H, EVERY, ...
                          EVERY * H);
meta.step_s = H;
meta.store_every = EVERY;
meta.U0_m_s = U0;
meta.initial_state = [0 0 0 0 0 0 0];
meta.conventions = ['mariner.m: delta_c = -ui, so a positive ui gives a positive (starboard) ' ...
                    'yaw rate; the stored delta is the state (the actual rudder, of the ' ...
                    'opposite sign to ui in a steady turn)'];
meta.rules = struct( ...
  'turn', 'ui = +rudder_deg from t = 0', ...
  'zigzag', ['ui = +rudder_deg from t = 0; at the start of each step, if psi >= +switch_deg ' ...
             'and r > 0 then ui = -rudder_deg, if psi <= -switch_deg and r < 0 then ' ...
             'ui = +rudder_deg'], ...
  'advance_transfer', ['north and east position where |psi - psi0| first reaches 90 deg, ' ...
                       'linear interpolation between steps'], ...
  'tactical_diameter', 'east position where |psi| first reaches 180 deg, interpolated', ...
  'overshoots', ['after each order reversal, the largest heading excursion beyond the ' ...
                 'switching heading before the next reversal (deg); the last, unfinished ' ...
                 'half-cycle is dropped']);
fprintf(fid, '{"meta": %s,\n', jsonencode(meta));

for k = 1:numel(runs)
  run = runs{k};
  [T, X, UI] = simulate(run, H, U0);
  keep = 1:EVERY:numel(T);
  m = measures(run, T, X, UI);
  fprintf(fid, '"%s": {"spec": %s, "measures": %s,\n', run.name, jsonencode(run), ...
          jsonencode(m));
  write_column(fid, 't', T(keep), '%.6g', false);
  names = {'u', 'v', 'r', 'x', 'y', 'psi', 'delta'};
  for j = 1:7
    write_column(fid, names{j}, X(keep, j), '%.10g', false);
  end
  write_column(fid, 'ui', UI(keep), '%.10g', true);
  if k < numel(runs)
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

function [T, X, UI] = simulate(run, H, U0)
% Every step of one manoeuvre: times, states (rows) and the rudder order held over each.
n = round(run.duration_s / H);
T = (0:n)' * H;
X = zeros(n + 1, 7);
UI = zeros(n + 1, 1);
x = zeros(7, 1);
ui = deg2rad(run.rudder_deg);
for k = 0:n
  if strcmp(run.kind, 'zigzag')
    psi = rad2deg(x(6));
    if psi >= run.switch_deg && x(3) > 0
      ui = -deg2rad(run.rudder_deg);
    elseif psi <= -run.switch_deg && x(3) < 0
      ui = deg2rad(run.rudder_deg);
    end
  end
  X(k + 1, :) = x';
  UI(k + 1) = ui;
  if k == n
    break
  end
  k1 = mariner(x, ui, U0);
  k2 = mariner(x + 0.5 * H * k1, ui, U0);
  k3 = mariner(x + 0.5 * H * k2, ui, U0);
  k4 = mariner(x + H * k3, ui, U0);
  x = x + H / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
end
end

function m = measures(run, T, X, UI)
% The manoeuvre's measures from every step (see meta.rules).
m = struct();
psi = X(:, 6);
if strcmp(run.kind, 'turn')
  m.advance_m = at_heading(abs(psi), pi / 2, X(:, 4));
  m.transfer_m = at_heading(abs(psi), pi / 2, X(:, 5));
  m.tactical_diameter_m = at_heading(abs(psi), pi, X(:, 5));
  U = sqrt((7.7175 + X(end, 1))^2 + X(end, 2)^2);
  m.steady_speed_m_s = U;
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
