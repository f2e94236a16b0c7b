// `dancerl policy plot` as a user runs it: a curve.csv becomes a PNG; a file that is not one
// is refused in one line naming it.

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "tests/support/run_command.hpp"

namespace dancerl {
namespace {

namespace fs = std::filesystem;

TEST(PolicyPlot, CurveBecomesAPngAndABadFileIsOneLine) {
  const fs::path dir = fs::temp_directory_path() / ("policy_plot_" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path csv = dir / "curve.csv", png = dir / "curve.png", bad = dir / "bad.csv";
  {
    std::ofstream out(csv);
    out << "iteration,mean_r_goal,eval_r_imit,eval_falls,eval_body_error_cm\n";
    for (int i = 0; i < 30; ++i)
      out << i << ',' << 0.6 + 0.001 * i << ','
          << (i % 10 == 9
                  ? std::to_string(0.7 + 0.002 * i) + "," + std::to_string(10 - i / 10) + ",9.5"
                  : ",,")
          << '\n';
    std::ofstream b(bad);
    b << "iteration,mean_r_goal\n1,abc\n";
  }
  const auto ok = testing::run_dancerl("policy plot " + csv.string() + " --out " + png.string());
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  ASSERT_TRUE(fs::exists(png));
  EXPECT_GT(fs::file_size(png), 1000u);
  const auto refused =
      testing::run_dancerl("policy plot " + bad.string() + " --out " + (dir / "b.png").string());
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_NE(refused.output.find(bad.string() + ": row 2: 'abc' is not a number"), std::string::npos)
      << refused.output;
  EXPECT_FALSE(fs::exists(dir / "b.png"));
  fs::remove_all(dir);
}

}  // namespace
}  // namespace dancerl
