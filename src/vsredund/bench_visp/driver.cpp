// paper-case2b through ViSP's C++ for `python -m vsredund.bench`: vpServo (EYEINHAND_CAMERA, 4 vpFeaturePoint,
// current interaction matrix, λ = 0.5), the large projection operator through secondaryTask(g, true) with
// g = 10 cm/s along x, and vpSimulatorCamera at dt = 0.04 s; stop once ‖e‖ < 1e-4 or after `max_iterations`
// (default 1500; 1 gives the fixed cost of a run: the set-up and one iteration, for the bench's marginal cost
// of an iteration). Prints: iterations, best CPU seconds per run over `runs` runs (std::clock: this process's
// CPU time, as the Python side measures with time.process_time, so that a loaded machine's preemptions count
// for neither), final ‖e‖.  Usage: driver [runs] [max_iterations]
#include <cstdio>
#include <cstdlib>
#include <ctime>

#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpPoint.h>
#include <visp3/robot/vpSimulatorCamera.h>
#include <visp3/visual_features/vpFeatureBuilder.h>
#include <visp3/visual_features/vpFeaturePoint.h>
#include <visp3/vs/vpServo.h>

static int run_once(int max_iterations, double *final_error) {
  const double a = 0.1;  // half side of the 0.2 m square, corners in vsredund's order
  vpPoint point[4] = {vpPoint(-a, -a, 0), vpPoint(a, -a, 0), vpPoint(a, a, 0), vpPoint(-a, a, 0)};
  const vpHomogeneousMatrix cdMo(0.0, 0.0, 0.5, 0, 0, 0);  // goal: target 0.5 m ahead
  vpHomogeneousMatrix cMo(-0.1, 0.1, 1.0, 0, 0, 0);         // start, as scenarios/paper-case2b.toml

  vpSimulatorCamera robot;
  robot.setSamplingTime(0.04);
  robot.setPosition(cMo.inverse());  // wMc with w = o

  vpServo task;
  task.setServo(vpServo::EYEINHAND_CAMERA);
  task.setInteractionMatrixType(vpServo::CURRENT);
  task.setLambda(0.5);
  vpFeaturePoint p[4], pd[4];
  for (int i = 0; i < 4; i++) {
    point[i].track(cdMo);
    vpFeatureBuilder::create(pd[i], point[i]);
    point[i].track(cMo);
    vpFeatureBuilder::create(p[i], point[i]);
    task.addFeature(p[i], pd[i]);
  }
  vpColVector g(6, 0.0);
  g[0] = 0.1;
  int k = 0;
  for (; k < max_iterations; k++) {
    cMo = robot.getPosition().inverse();
    for (int i = 0; i < 4; i++) {
      point[i].track(cMo);
      vpFeatureBuilder::create(p[i], point[i]);
    }
    vpColVector v = task.computeControlLaw();
    v += task.secondaryTask(g, true);
    *final_error = task.getError().frobeniusNorm();
    if (*final_error < 1e-4) return k + 1;  // converged at iteration k: nothing applied
    robot.setVelocity(vpRobot::CAMERA_FRAME, v);
  }
  return max_iterations;
}

int main(int argc, char **argv) {
  const int runs = argc > 1 ? std::atoi(argv[1]) : 200;
  const int max_iterations = argc > 2 ? std::atoi(argv[2]) : 1500;
  double best = 1e30, final_error = 0.0;
  int iterations = 0;
  for (int r = 0; r < runs; r++) {
    const std::clock_t t0 = std::clock();
    iterations = run_once(max_iterations, &final_error);
    const double dt = static_cast<double>(std::clock() - t0) / CLOCKS_PER_SEC;
    if (dt < best) best = dt;
  }
  std::printf("%d %.9g %.6g\n", iterations, best, final_error);
  return 0;
}
