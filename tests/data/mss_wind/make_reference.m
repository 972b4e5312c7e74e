% Reference values of MSS's wind-load functions for tests/test_wind.py.
%
% Runs MSS's LIBRARY/environment/isherwood72.m and blendermann94.m, unchanged, at random
% inputs drawn from a fixed seed and writes inputs and outputs to CSV files beside this
% script.  MSS itself is not part of seapilot: point MSS_DIR at a checkout of the public
% repository cybergalactic/MSS (MIT licence), e.g.
%
%   MSS_DIR=/path/to/MSS octave --no-gui --quiet tests/data/mss_wind/make_reference.m
%
% The CSV files are committed; the tests read them (CI has no Octave).

mss = getenv('MSS_DIR');
if isempty(mss)
  error('set MSS_DIR to a checkout of cybergalactic/MSS');
end
addpath(fullfile(mss, 'LIBRARY', 'environment'));
here = fileparts(mfilename('fullpath'));
rand('state', 20261215);

% ---- isherwood72(gamma_r, V_r, Loa, B, ALw, AFw, A_SS, S, C, M) ------------------------
% 20 random states over two turns of gamma_r (both signs: MSS folds the angle into 0-180
% deg and applies sign(gamma_r)), plus the table's edges (0, 10, 180, 190, -90 deg).
n = 20;
gam = [(rand(n, 1) * 4 - 2) * pi; deg2rad([0; 10; 180; 190; -90])];
m = numel(gam);
fid = fopen(fullfile(here, 'isherwood72.csv'), 'w');
fprintf(fid, 'gamma_r,V_r,Loa,B,ALw,AFw,A_SS,S,C,M,tauX,tauY,tauN,CX,CY,CN\n');
for i = 1:m
  Loa = 20 + 280 * rand();
  B = Loa * (0.1 + 0.15 * rand());
  H = 2 + 18 * rand();               % mean height of the lateral projection
  ALw = Loa * H;
  AFw = B * H * (0.4 + 0.6 * rand());
  A_SS = ALw * (0.1 + 0.5 * rand());
  S = Loa * (1 + rand());
  C = Loa * (0.3 + 0.4 * rand());
  M = floor(4 * rand());
  V_r = 40 * rand();
  [tau, CX, CY, CN] = isherwood72(gam(i), V_r, Loa, B, ALw, AFw, A_SS, S, C, M);
  fprintf(fid, '%.17g,', [gam(i), V_r, Loa, B, ALw, AFw, A_SS, S, C, M, tau(:)', CX, CY]);
  fprintf(fid, '%.17g\n', CN);
end
fclose(fid);

% ---- blendermann94(gamma_r, V_r, AFw, ALw, sH, sL, Loa, vessel_no) ---------------------
% Every one of the 17 vessel types once, plus 5 more random ones; gamma_r over a turn
% (MSS takes it as given, no wrapping) and the edges 0, pi/2, pi.
n = 22;
gam = [(rand(n, 1) * 2 - 1) * pi; 0; pi / 2; pi];
vessel = [(1:17)'; 1 + floor(17 * rand(n - 17 + 3, 1))];
m = numel(gam);
fid = fopen(fullfile(here, 'blendermann94.csv'), 'w');
fprintf(fid, 'gamma_r,V_r,AFw,ALw,sH,sL,Loa,vessel_no,tauX,tauY,tauN,CX,CY,CK,CN\n');
for i = 1:m
  Loa = 20 + 280 * rand();
  H = 2 + 18 * rand();
  ALw = Loa * H;
  AFw = Loa * (0.1 + 0.15 * rand()) * H * (0.4 + 0.6 * rand());
  sH = H * (0.3 + 0.5 * rand());
  sL = Loa * (0.2 * rand() - 0.1);
  V_r = 40 * rand();
  [tau, CX, CY, CK, CN] = blendermann94(gam(i), V_r, AFw, ALw, sH, sL, Loa, vessel(i));
  fprintf(fid, '%.17g,', [gam(i), V_r, AFw, ALw, sH, sL, Loa, vessel(i), tau(:)', CX, CY, CK]);
  fprintf(fid, '%.17g\n', CN);
end
fclose(fid);

% A vector call, as MSS's own exWindForce.m makes it (a column of angles 0:10:180 deg).
gam = deg2rad((0:10:180)');
[tau, CX, CY, CK, CN] = blendermann94(gam, 20, 160.7, 434.8, 5.1, 1.48, 55.0, 13);
[tau_i, CXi, CYi, CNi] = isherwood72(gam, 20, 100, 30, 900, 300, 100, 100, 50, 2);
fid = fopen(fullfile(here, 'vector_calls.csv'), 'w');
fprintf(fid, 'gamma_r,b_tauX,b_tauY,b_tauN,b_CX,b_CY,b_CK,b_CN,i_tauX,i_tauY,i_tauN,i_CX,i_CY,i_CN\n');
for i = 1:numel(gam)
  fprintf(fid, '%.17g,', [gam(i), tau(:, i)', CX(i), CY(i), CK(i), CN(i), tau_i(:, i)', ...
                          CXi(i), CYi(i)]);
  fprintf(fid, '%.17g\n', CNi(i));
end
fclose(fid);
printf('wrote isherwood72.csv, blendermann94.csv, vector_calls.csv in %s\n', here);
