% make_pchip_reference.m -- reference vectors for interfacelab's PCHIP and spectrum tests.
%
% Run from this folder:   octave --no-gui --quiet make_pchip_reference.m
% Writes plain text files (one number per line, %.17g) next to this script:
%   pchip_<case>_{y,x,yq,xq}.txt          interp1(y, x, yq, 'pchip')
%   spectrum_<case>_{points_y,points_x,offsets,period,n,yq,samples,hk2,w2}.txt
% offsets are 0-based (Python convention); period is NaN for open interfaces.

1;

function write_vec(name, v)
  fid = fopen(name, "w");
  fprintf(fid, "%.17g\n", v(:));
  fclose(fid);
end

function pchip_case(name, y, x, yq)
  xq = interp1(y, x, yq, "pchip");
  xq(isna(xq)) = NaN;    % interp1 marks points outside the data with NA; write them as NaN
  write_vec(sprintf("pchip_%s_y.txt", name), y);
  write_vec(sprintf("pchip_%s_x.txt", name), x);
  write_vec(sprintf("pchip_%s_yq.txt", name), yq);
  write_vec(sprintf("pchip_%s_xq.txt", name), xq);
end

function yq = queries(y)
  % dense grid over the range, the nodes themselves, both ends, and two points outside
  ys = sort(y(:));
  yq = [linspace(ys(1), ys(end), 257)'; ys; ys(1) - 0.5; ys(end) + 0.5];
end

function h = remove_trend(s, yq, detrend_kind)
  h = s(:) - mean(s);
  if strcmp(detrend_kind, "linear")
    A = [ones(numel(yq), 1), yq(:)];
    h = h - A * (A \ h);
    h = h - mean(h);
  end
end

function spectrum_case(name, ys, xs, period, n, detrend_kind)
  % ys, xs: cell arrays of polylines (raw, as Python receives them)
  M = numel(ys);
  offsets = zeros(M + 1, 1);
  for i = 1:M
    offsets(i + 1) = offsets(i) + numel(ys{i});
  end
  if isnan(period)
    lo = -Inf; hi = Inf;
    for i = 1:M
      lo = max(lo, min(ys{i})); hi = min(hi, max(ys{i}));
    end
    L = hi - lo;
    yq = lo + ((0:n-1)' + 0.5) * L / n;
  else
    L = period;
    yq = (0:n-1)' * L / n;
  end
  samples = zeros(M, n); hk2 = zeros(M, floor(n / 2)); w2 = zeros(M, 1);
  for i = 1:M
    y = ys{i}(:); x = xs{i}(:);
    if isnan(period)
      s = interp1(y, x, yq, "pchip");
    else
      % wrap into [0, L), sort, pad with two points from each end shifted by -L / +L
      yw = mod(y, L); [yw, p] = sort(yw); xw = x(p);
      ypad = [yw(end-1:end) - L; yw; yw(1:2) + L];
      xpad = [xw(end-1:end); xw; xw(1:2)];
      s = interp1(ypad, xpad, yq, "pchip");
    end
    h = remove_trend(s, yq, detrend_kind);
    F = fft(h) / n;
    samples(i, :) = s(:)';
    hk2(i, :) = abs(F(2:floor(n / 2) + 1)').^2;
    w2(i) = mean(h.^2);
  end
  py = []; px = [];
  for i = 1:M
    py = [py; ys{i}(:)]; px = [px; xs{i}(:)];
  end
  write_vec(sprintf("spectrum_%s_points_y.txt", name), py);
  write_vec(sprintf("spectrum_%s_points_x.txt", name), px);
  write_vec(sprintf("spectrum_%s_offsets.txt", name), offsets);
  write_vec(sprintf("spectrum_%s_period.txt", name), period);
  write_vec(sprintf("spectrum_%s_n.txt", name), n);
  write_vec(sprintf("spectrum_%s_yq.txt", name), yq);
  write_vec(sprintf("spectrum_%s_samples.txt", name), samples');   % row by row
  write_vec(sprintf("spectrum_%s_hk2.txt", name), hk2');
  write_vec(sprintf("spectrum_%s_w2.txt", name), w2);
end

rand("state", 20240611);
randn("state", 20240611);

% ---- single-curve interp1(..., 'pchip') cases
y = cumsum(0.05 + rand(40, 1)); x = randn(40, 1);
pchip_case("random", y, x, queries(y));

y = cumsum(0.1 + 2 * rand(30, 1)); x = cumsum(rand(30, 1) .^ 3 * 4);     % strictly monotone
pchip_case("monotone", y, x, queries(y));

y = [0 0.7 1.1 2.0 3.5 3.6 4.9 6.0 6.2 7.5 9.0 9.4 11.0];
x = [0 0   1   1   0.5 -1  -1  2   2   2   0   3   3];                     % flat runs, extrema
pchip_case("flat_sign", y, x, queries(y));

y = [0 1 2 3 4 5 6 7];
x = [0 1 6 7 7.5 10 15 16];                % three-point end slopes of the wrong sign -> 0
pchip_case("end_zero", y, x, queries(y));

y = [0 1.5 2.0 2.6 4.0 4.3 5.0];
x = [0 1 -14 -13 -20 -23 -21];             % direction changes at both ends -> clip to 3*secant
pchip_case("end_clip", y, x, queries(y));

y = [0 0.3 1]; x = [1 -1 2];
pchip_case("three_points", y, x, queries(y));

y = [2 5]; x = [1 -3];
pchip_case("two_points", y, x, queries(y));

y = [3.0 0.5 2.2 1.0 4.1 0.0]; x = [1 2 -1 0.5 3 2];                       % unsorted input
pchip_case("unsorted", y, x, queries(y));

% ---- spectra: open interfaces, linear detrend, window = intersection of y ranges
ys = {}; xs = {};
for i = 1:3
  m = 45 + 5 * i;
  y = 1.5 * i - 2 + cumsum(0.2 + 1.1 * rand(m, 1));
  ys{i} = y; xs{i} = cumsum(randn(m, 1)) * 0.4 + 0.1 * y;
end
spectrum_case("open_even", ys, xs, NaN, 32, "linear");
spectrum_case("open_odd", ys, xs, NaN, 31, "linear");

% ---- spectra: periodic interfaces (given to interp1 already wrapped and padded above)
L = 24.5;
ys = {}; xs = {};
m = 30; y = sort(rand(m, 1)) * L; ys{1} = y; xs{1} = randn(m, 1);                % in [0, L)
m = 26; y = 7.3 + sort(rand(m, 1)) * L; ys{2} = y; xs{2} = cumsum(randn(m, 1));  % unwrapped
m = 33; y = rand(m, 1) * L - 3.0; ys{3} = y; xs{3} = sin(2 * pi * y / L) + 0.3 * randn(m, 1);  % unsorted
spectrum_case("periodic", ys, xs, L, round(L), "none");
