// Case 2b of Marey & Chaumette (ICRA 2010, Fig. 3b) run by ViSP itself: eq 29 with ViSP's large projection
// operator (vpServo::secondaryTask(g, true)) on ViSP's free-flying camera. Written for
// tests/test_visp_switch.py, which compares every iteration with `switch = "visp"`, e0 = 0.1, e1 = 0.7.
//
// Usage: case2b_visp ITERATIONS  — prints one line per iteration: k ||e|| vx vy vz wx wy wz (%.17g).
#include <cstdio>
#include <cstdlib>

#include <visp3/core/vpHomogeneousMatrix.h>
#include <visp3/core/vpPoint.h>
#include <visp3/robot/vpSimulatorCamera.h>
#include <visp3/visual_features/vpFeatureBuilder.h>
#include <visp3/visual_features/vpFeaturePoint.h>
#include <visp3/vs/vpServo.h>

int main(int argc, char **argv)
{
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s ITERATIONS\n", argv[0]);
    return 2;
  }
  const int iterations = std::atoi(argv[1]);
  const double half_side_m = 0.1;  // [target] side = 0.2 m
  const double dt_s = 0.04;

  // Target pose in the camera frame (translation m, theta-u rad), as the scenario's [camera] start/goal.
  vpHomogeneousMatrix cdMo(0.0, 0.0, 0.5, 0.0, 0.0, 0.0);
  vpHomogeneousMatrix cMo(-0.1, 0.1, 1.0, 0.0, 0.0, 0.0);

  vpPoint corners[4];
  corners[0].setWorldCoordinates(-half_side_m, -half_side_m, 0);
  corners[1].setWorldCoordinates(half_side_m, -half_side_m, 0);
  corners[2].setWorldCoordinates(half_side_m, half_side_m, 0);
  corners[3].setWorldCoordinates(-half_side_m, half_side_m, 0);

  vpServo task;
  task.setServo(vpServo::EYEINHAND_CAMERA);
  task.setInteractionMatrixType(vpServo::CURRENT);  // [controller] depth = "current"
  task.setLambda(0.5);

  vpFeaturePoint s[4], s_star[4];
  for (int i = 0; i < 4; i++) {
    corners[i].track(cdMo);
    vpFeatureBuilder::create(s_star[i], corners[i]);
    corners[i].track(cMo);
    vpFeatureBuilder::create(s[i], corners[i]);
    task.addFeature(s[i], s_star[i]);
  }

  vpSimulatorCamera robot;
  robot.setSamplingTime(dt_s);
  // No saturation: the scenario has none (ViSP's defaults would clip the first iterations).
  robot.setMaxTranslationVelocity(1e6);
  robot.setMaxRotationVelocity(1e6);
  vpHomogeneousMatrix wMc;
  robot.getPosition(wMc);
  const vpHomogeneousMatrix wMo = wMc * cMo;

  vpColVector g(6, 0.0);  // [secondary] velocity = [0.1, 0, 0, 0, 0, 0]: 10 cm/s along x
  g[0] = 0.1;

  for (int k = 0; k < iterations; k++) {
    robot.getPosition(wMc);
    cMo = wMc.inverse() * wMo;
    for (int i = 0; i < 4; i++) {
      corners[i].track(cMo);
      vpFeatureBuilder::create(s[i], corners[i]);
    }
    vpColVector v = task.computeControlLaw();
    v += task.secondaryTask(g, true);
    std::printf("%d %.17g", k, task.getError().frobeniusNorm());
    for (unsigned int j = 0; j < 6; j++)
      std::printf(" %.17g", v[j]);
    std::printf("\n");
    robot.setVelocity(vpRobot::CAMERA_FRAME, v);
  }
  return 0;
}
