// TrialReferences: which path, plane and targets a stopped trial's metrics use, for each
// combination of Path topic (usable, unusable, none), task file (present, missing) and
// logger.metrics.reference; against the lab's own task files.
#include <gtest/gtest.h>

#include "avf/logger/trial_reference.hpp"
#include "logger_test_util.hpp"

namespace avf::logger {
namespace {

class TrialReferencesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    tasks_ = scratch_.path() / "tasks";
    std::filesystem::copy(std::filesystem::path(AVF_SOURCE_DIR) / "configs" / "tasks", tasks_);
  }
  TopicPath topic() const { return {test::straight_path(0.3), "path topic: line v4", ""}; }
  test::ScratchDir scratch_;
  std::filesystem::path tasks_;
};

TEST_F(TrialReferencesTest, UsesTheTopicPathWithTheTaskFilesPlaneAndTargets) {
  TrialReferences refs(tasks_, ReferenceSource::kPathTopic);
  const auto t = topic();
  std::string why;
  const auto r = refs.resolve(2, &t, why);
  ASSERT_TRUE(r) << why;
  EXPECT_TRUE(why.empty());
  EXPECT_EQ(r->source, "path topic: line v4");
  EXPECT_NEAR(r->path.length(), 0.3, 1e-9);
  const auto task = path::load_task(tasks_ / "task2.json");
  EXPECT_TRUE(r->plane_normal.isApprox(task.plane.normal));
  ASSERT_EQ(r->targets.size(), task.targets.size());
  EXPECT_FALSE(r->targets.empty());
  EXPECT_TRUE(r->targets.front().isApprox(task.targets.front().centre));
}

TEST_F(TrialReferencesTest, TaskOneHasNoTargets) {
  TrialReferences refs(tasks_, ReferenceSource::kPathTopic);
  const auto t = topic();
  std::string why;
  const auto r = refs.resolve(1, &t, why);
  ASSERT_TRUE(r) << why;
  EXPECT_TRUE(r->targets.empty());
}

TEST_F(TrialReferencesTest, AnUnusableTopicPathFallsBackToTheTaskFileWithANote) {
  TrialReferences refs(tasks_, ReferenceSource::kPathTopic);
  const TopicPath bad{{}, "", "frames not orthonormal"};
  std::string why;
  const auto r = refs.resolve(3, &bad, why);
  ASSERT_TRUE(r);
  EXPECT_EQ(why, "path topic unusable: frames not orthonormal; ");
  EXPECT_EQ(r->source, "task file: " + (tasks_ / "task3.json").string());
  EXPECT_NEAR(r->path.length(), path::load_task(tasks_ / "task3.json").path.length(), 1e-12);
}

TEST_F(TrialReferencesTest, NoTopicPathMeansTheTaskFile) {
  TrialReferences refs(tasks_, ReferenceSource::kPathTopic);
  std::string why;
  const auto r = refs.resolve(1, nullptr, why);
  ASSERT_TRUE(r);
  EXPECT_TRUE(why.empty());
  EXPECT_EQ(r->source, "task file: " + (tasks_ / "task1.json").string());
}

TEST_F(TrialReferencesTest, TaskFileModeIgnoresTheTopic) {
  TrialReferences refs(tasks_, ReferenceSource::kTaskFile);
  const auto t = topic();
  std::string why;
  const auto r = refs.resolve(2, &t, why);
  ASSERT_TRUE(r);
  EXPECT_EQ(r->source, "task file: " + (tasks_ / "task2.json").string());
}

TEST_F(TrialReferencesTest, WithoutATaskFileThePlaneIsFittedAndThereAreNoTargets) {
  TrialReferences refs(scratch_.path() / "no-tasks-here", ReferenceSource::kPathTopic);
  const TopicPath circle{test::circle_path(), "path topic: circle v1", ""};
  std::string why;
  const auto r = refs.resolve(2, &circle, why);
  ASSERT_TRUE(r) << why;
  EXPECT_TRUE(r->targets.empty());
  EXPECT_NEAR(std::abs(r->plane_normal.normalized().z()), 1.0, 1e-6);  // the circle lies in z = 0
  EXPECT_EQ(r->source.rfind("path topic: circle v1 (plane fitted to the path; no targets: ", 0), 0u) << r->source;
}

TEST_F(TrialReferencesTest, NeitherTopicNorTaskFileIsARefusalWithBothReasons) {
  TrialReferences refs(scratch_.path() / "no-tasks-here", ReferenceSource::kPathTopic);
  const TopicPath bad{{}, "", "too few samples"};
  std::string why;
  EXPECT_FALSE(refs.resolve(1, &bad, why));
  EXPECT_EQ(why.rfind("path topic unusable: too few samples; no Path received and the task file is unusable: ", 0), 0u)
      << why;
  why.clear();
  EXPECT_FALSE(refs.resolve(1, nullptr, why));
  EXPECT_EQ(why.rfind("no Path received and the task file is unusable: ", 0), 0u) << why;
}

TEST_F(TrialReferencesTest, ALoadedTaskFileIsKept) {
  TrialReferences refs(tasks_, ReferenceSource::kTaskFile);
  std::string why;
  ASSERT_TRUE(refs.resolve(2, nullptr, why));
  std::filesystem::remove(tasks_ / "task2.json");
  EXPECT_TRUE(refs.resolve(2, nullptr, why)) << why;
}

TEST(ReferenceSource, FromItsConfigurationName) {
  EXPECT_EQ(reference_source_from_string("path_topic"), ReferenceSource::kPathTopic);
  EXPECT_EQ(reference_source_from_string("task_file"), ReferenceSource::kTaskFile);
  EXPECT_THROW(reference_source_from_string("topic"), std::invalid_argument);
}

}  // namespace
}  // namespace avf::logger
