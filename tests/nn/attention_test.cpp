// Self- and cross-attention: backward against central finite differences in double
// (step 1e-5, sup-norm relative error <= 1e-6), the float instantiation against the double
// one, and RoPE's relative-position property on the attention weights.

#include "core/nn/attention.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <tuple>

#include "tests/nn/gradient_check.hpp"

namespace dancerl::nn {
namespace {

using testing::gradients_match;
using testing::Md;
using testing::Mf;
using testing::numeric_gradient;
using testing::random_matrix;
using testing::random_params;
using testing::span_of;
using testing::weighted_sum;

constexpr double kFdTolerance = 1e-6;

AttentionConfig small_config(bool rope, RopeConvention convention = RopeConvention::interleaved) {
  AttentionConfig config;
  config.width = 8;
  config.heads = 2;
  config.rope.enabled = rope;
  config.rope.convention = convention;
  return config;
}

double max_relative(const Mf& f, const Md& d) {
  return (f.cast<double>() - d).cwiseAbs().maxCoeff() / d.cwiseAbs().maxCoeff();
}

class SelfAttentionTest : public ::testing::TestWithParam<std::tuple<bool, RopeConvention>> {};

TEST_P(SelfAttentionTest, BackwardMatchesFiniteDifferences) {
  const auto [rope, convention] = GetParam();
  ParamLayout layout;
  const SelfAttention<double> attention(layout, "attn", small_config(rope, convention));
  Buffer<double> params = random_params(layout, 1);
  const Index tokens = 5;
  Md x = random_matrix(2 * tokens, 8, 2);
  const Md w = random_matrix(2 * tokens, 8, 3);
  auto loss = [&] {
    SelfAttention<double>::Workspace ws;
    return weighted_sum(attention.forward(params, x, tokens, ws), w);
  };
  SelfAttention<double>::Workspace ws;
  attention.forward(params, x, tokens, ws);
  Buffer<double> grads = layout.zeros<double>();
  const Md dx = attention.backward(params, w, ws, grads);
  EXPECT_TRUE(gradients_match(grads, numeric_gradient(params, loss), kFdTolerance));
  EXPECT_TRUE(gradients_match(span_of(dx), numeric_gradient(span_of(x), loss), kFdTolerance));

  // Float against double, forward and backward.
  ParamLayout layout_f;
  const SelfAttention<float> attention_f(layout_f, "attn", small_config(rope, convention));
  const Buffer<float> params_f = testing::cast_buffer<float>(params);
  const Mf x_f = x.cast<float>();
  SelfAttention<float>::Workspace ws_f;
  EXPECT_LT(max_relative(attention_f.forward(params_f, x_f, tokens, ws_f), ws.out.y), 1e-5);
  Buffer<float> grads_f = layout_f.zeros<float>();
  EXPECT_LT(max_relative(attention_f.backward(params_f, w.cast<float>(), ws_f, grads_f), dx), 1e-5);
}

INSTANTIATE_TEST_SUITE_P(Rope, SelfAttentionTest,
                         ::testing::Values(std::tuple{false, RopeConvention::interleaved},
                                           std::tuple{true, RopeConvention::interleaved},
                                           std::tuple{true, RopeConvention::half}),
                         [](const auto& info) -> std::string {
                           if (!std::get<0>(info.param)) return "none";
                           return std::get<1>(info.param) == RopeConvention::half ? "half"
                                                                                  : "interleaved";
                         });

TEST(SelfAttention, SequencesDoNotSeeEachOther) {
  ParamLayout layout;
  const SelfAttention<double> attention(layout, "attn", small_config(true));
  const Buffer<double> params = random_params(layout, 4);
  const Index tokens = 4;
  Md x = random_matrix(3 * tokens, 8, 5);
  SelfAttention<double>::Workspace ws;
  const Md y = attention.forward(params, x, tokens, ws);
  x.middleRows(tokens, tokens).setRandom();  // change sequence 1 only
  const Md y2 = attention.forward(params, x, tokens, ws);
  EXPECT_EQ(y.topRows(tokens), y2.topRows(tokens));
  EXPECT_EQ(y.bottomRows(tokens), y2.bottomRows(tokens));
  EXPECT_GT((y.middleRows(tokens, tokens) - y2.middleRows(tokens, tokens)).norm(), 1e-3);
  // Each row of the attention weights is a distribution.
  EXPECT_LT((ws.probs.rowwise().sum().array() - 1.0).abs().maxCoeff(), 1e-12);
  EXPECT_EQ(ws.probs.rows(), 3 * 2 * tokens);
}

TEST(SelfAttention, RopeScoresDependOnlyOnRelativePositions) {
  // The same tokens placed at positions 0..n-1 or 37..36+n give the same attention weights
  // (and outputs), since q_m . k_n depends on m - n only; without RoPE the weights differ.
  const Index tokens = 6;
  AttentionConfig at_zero = small_config(true);
  AttentionConfig shifted = at_zero;
  shifted.rope.first_position = 37;
  AttentionConfig no_rope = small_config(false);
  ParamLayout layout_a, layout_b, layout_c;
  const SelfAttention<double> a(layout_a, "attn", at_zero);
  const SelfAttention<double> b(layout_b, "attn", shifted);
  const SelfAttention<double> c(layout_c, "attn", no_rope);
  const Buffer<double> params = random_params(layout_a, 6);
  const Md x = random_matrix(2 * tokens, 8, 7);
  SelfAttention<double>::Workspace ws_a, ws_b, ws_c;
  const Md y_a = a.forward(params, x, tokens, ws_a);
  const Md y_b = b.forward(params, x, tokens, ws_b);
  c.forward(params, x, tokens, ws_c);
  EXPECT_LT((ws_a.probs - ws_b.probs).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((y_a - y_b).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_GT((ws_a.probs - ws_c.probs).cwiseAbs().maxCoeff(), 1e-3);
  // But q and k themselves were rotated differently.
  EXPECT_GT((ws_a.qkv - ws_b.qkv).cwiseAbs().maxCoeff(), 1e-3);
}

TEST(SelfAttention, WeightDropoutMatchesFiniteDifferencesAndFollowsSequences) {
  AttentionConfig config = small_config(true);
  config.dropout = 0.3;
  ParamLayout layout;
  const SelfAttention<double> attention(layout, "attn", config);
  Buffer<double> params = random_params(layout, 15);
  const Index tokens = 5;
  Md x = random_matrix(2 * tokens, 8, 16);
  const Md w = random_matrix(2 * tokens, 8, 17);
  const Pass pass{true, 5, 0};
  auto loss = [&] {
    SelfAttention<double>::Workspace ws;
    return weighted_sum(attention.forward(params, x, tokens, pass, ws), w);
  };
  SelfAttention<double>::Workspace ws;
  const Md y = attention.forward(params, x, tokens, pass, ws);
  ASSERT_TRUE(ws.dropout.active);
  const double dropped_share = (ws.dropout.keep.array() == 0).cast<double>().mean();
  EXPECT_GT(dropped_share, 0.1);  // 100 weights, p = 0.3
  EXPECT_LT(dropped_share, 0.5);
  Buffer<double> grads = layout.zeros<double>();
  const Md dx = attention.backward(params, w, ws, grads);
  EXPECT_TRUE(gradients_match(grads, numeric_gradient(params, loss), kFdTolerance));
  EXPECT_TRUE(gradients_match(span_of(dx), numeric_gradient(span_of(x), loss), kFdTolerance));

  // Sequence 1 alone, as the second shard of the batch, draws the same mask.
  const Md second = x.bottomRows(tokens);
  SelfAttention<double>::Workspace ws_second;
  const Md y_second = attention.forward(params, second, tokens, Pass{true, 5, 1}, ws_second);
  EXPECT_LT((y_second - y.bottomRows(tokens)).cwiseAbs().maxCoeff(), 1e-12);
  // Inference: no dropout.
  SelfAttention<double>::Workspace ws_eval;
  attention.forward(params, x, tokens, ws_eval);
  EXPECT_FALSE(ws_eval.dropout.active);
}

TEST(CrossAttention, BackwardMatchesFiniteDifferences) {
  for (const bool rope : {false, true}) {
    AttentionConfig config = small_config(rope);
    config.context_width = 6;
    ParamLayout layout;
    const CrossAttention<double> attention(layout, "cross", config);
    Buffer<double> params = random_params(layout, 8);
    const Index tokens = 4, context_tokens = 7;
    Md x = random_matrix(2 * tokens, 8, 9);
    Md context = random_matrix(2 * context_tokens, 6, 10);
    const Md w = random_matrix(2 * tokens, 8, 11);
    auto loss = [&] {
      CrossAttention<double>::Workspace ws;
      return weighted_sum(attention.forward(params, x, tokens, context, context_tokens, ws), w);
    };
    CrossAttention<double>::Workspace ws;
    attention.forward(params, x, tokens, context, context_tokens, ws);
    Buffer<double> grads = layout.zeros<double>();
    const Md dx = attention.backward(params, w, ws, grads);
    EXPECT_TRUE(gradients_match(grads, numeric_gradient(params, loss), kFdTolerance)) << rope;
    EXPECT_TRUE(gradients_match(span_of(dx), numeric_gradient(span_of(x), loss), kFdTolerance));
    EXPECT_TRUE(gradients_match(span_of(ws.d_context()), numeric_gradient(span_of(context), loss),
                                kFdTolerance));
    EXPECT_EQ(ws.probs.rows(), 2 * 2 * tokens);
    EXPECT_EQ(ws.probs.cols(), context_tokens);
  }
}

// Fixed leading context tokens (the music tokens of a chain): two passes that attend to
// [fixed; their own tokens] give the outputs of the whole-context forward, and the
// accumulated fixed gradient, pushed through kv_proj once, the summed whole-context one.
TEST(CrossAttention, FixedContextTokensEqualTheWholeContext) {
  for (const bool rope : {false, true}) {
    AttentionConfig config = small_config(rope);
    config.context_width = 6;
    ParamLayout layout;
    const CrossAttention<double> attention(layout, "cross", config);
    const Buffer<double> params = random_params(layout, 15);
    const Index tokens = 4, fixed_tokens = 5, rest_tokens = 2, all = fixed_tokens + rest_tokens;
    const Md fixed_context = random_matrix(2 * fixed_tokens, 6, 16);
    FixedContext<double> fixed;
    attention.precompute(params, fixed_context, fixed_tokens, fixed);
    Buffer<double> whole_grads = layout.zeros<double>(), fixed_grads = layout.zeros<double>();
    Md whole_d_fixed = Md::Zero(2 * fixed_tokens, 6);
    for (int pass = 0; pass < 2; ++pass) {
      const Md x = random_matrix(2 * tokens, 8, 17 + static_cast<uint64_t>(pass));
      const Md rest = random_matrix(2 * rest_tokens, 6, 19 + static_cast<uint64_t>(pass));
      const Md w = random_matrix(2 * tokens, 8, 21 + static_cast<uint64_t>(pass));
      Md context(2 * all, 6);
      for (Index s = 0; s < 2; ++s) {
        context.middleRows(s * all, fixed_tokens) =
            fixed_context.middleRows(s * fixed_tokens, fixed_tokens);
        context.middleRows(s * all + fixed_tokens, rest_tokens) =
            rest.middleRows(s * rest_tokens, rest_tokens);
      }
      CrossAttention<double>::Workspace whole_ws, fixed_ws;
      const Md y = attention.forward(params, x, tokens, context, all, whole_ws);
      const Md y_fixed =
          attention.forward(params, x, tokens, fixed, rest, rest_tokens, Pass{}, fixed_ws);
      EXPECT_LT((y_fixed - y).cwiseAbs().maxCoeff(), 1e-12) << rope;
      const Md dx = attention.backward(params, w, whole_ws, whole_grads);
      const Md dx_fixed = attention.backward(params, w, fixed_ws, fixed_grads);
      EXPECT_LT((dx_fixed - dx).cwiseAbs().maxCoeff(), 1e-12);
      for (Index s = 0; s < 2; ++s) {
        whole_d_fixed.middleRows(s * fixed_tokens, fixed_tokens) +=
            whole_ws.d_context().middleRows(s * all, fixed_tokens);
        const Md d_rest = whole_ws.d_context().middleRows(s * all + fixed_tokens, rest_tokens);
        EXPECT_LT((fixed_ws.d_context().middleRows(s * rest_tokens, rest_tokens) - d_rest)
                      .cwiseAbs()
                      .maxCoeff(),
                  1e-12);
      }
    }
    attention.backward_fixed(params, fixed, fixed_grads);
    EXPECT_LT((fixed.d_context() - whole_d_fixed).cwiseAbs().maxCoeff(), 1e-12);
    double worst = 0, largest = 0;
    for (size_t i = 0; i < whole_grads.size(); ++i) {
      worst = std::max(worst, std::abs(fixed_grads[i] - whole_grads[i]));
      largest = std::max(largest, std::abs(whole_grads[i]));
    }
    EXPECT_GT(largest, 0.1);
    EXPECT_LT(worst, 1e-12 * largest) << rope;
  }
}

TEST(CrossAttention, RopeWeightsDependOnlyOnRelativePositions) {
  AttentionConfig config = small_config(true);
  AttentionConfig shifted = config;
  shifted.rope.first_position = 100;
  ParamLayout layout_a, layout_b;
  const CrossAttention<double> a(layout_a, "cross", config);
  const CrossAttention<double> b(layout_b, "cross", shifted);
  const Buffer<double> params = random_params(layout_a, 12);
  const Md x = random_matrix(5, 8, 13);
  const Md context = random_matrix(9, 8, 14);
  CrossAttention<double>::Workspace ws_a, ws_b;
  a.forward(params, x, 5, context, 9, ws_a);
  b.forward(params, x, 5, context, 9, ws_b);
  EXPECT_LT((ws_a.probs - ws_b.probs).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(AttentionDeathTest, MismatchedSequencesAbort) {
  AttentionConfig config = small_config(false);
  ParamLayout layout;
  const CrossAttention<double> attention(layout, "cross", config);
  const Buffer<double> params = layout.zeros<double>();
  const Md x = Md::Zero(2 * 4, 8);
  const Md context = Md::Zero(3 * 5, 8);  // 3 sequences of context for 2 of queries
  CrossAttention<double>::Workspace ws;
  EXPECT_DEATH(attention.forward(params, x, 4, context, 5, ws), "different numbers of sequences");
}

}  // namespace
}  // namespace dancerl::nn
