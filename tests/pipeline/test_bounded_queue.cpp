#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "supervins/pipeline/bounded_queue.h"

namespace supervins {
namespace {

TEST(BoundedQueue, DeliversEverythingInOrderAcrossThreads) {
  BoundedQueue<int> queue(3);
  std::thread producer([&] {
    for (int i = 0; i < 1000; ++i) ASSERT_TRUE(queue.push(i));
    queue.close();
  });
  int expected = 0;
  while (auto v = queue.pop()) EXPECT_EQ(*v, expected++);
  producer.join();
  EXPECT_EQ(expected, 1000);
}

TEST(BoundedQueue, AFullQueueBlocksTheProducer) {
  BoundedQueue<int> queue(2);
  std::atomic<int> pushed{0};
  std::thread producer([&] {
    for (int i = 0; i < 5; ++i) {
      queue.push(i);
      ++pushed;
    }
  });
  // Without a consumer the producer can get exactly `capacity` items in.
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(pushed.load(), 2);
  EXPECT_EQ(queue.pop().value(), 0);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  EXPECT_EQ(pushed.load(), 3);
  for (int i = 1; i < 5; ++i) EXPECT_EQ(queue.pop().value(), i);
  producer.join();
}

TEST(BoundedQueue, CloseDrainsThenEndsAndRefusesPushes) {
  BoundedQueue<int> queue(4);
  queue.push(1);
  queue.push(2);
  queue.close();
  EXPECT_FALSE(queue.push(3));
  EXPECT_EQ(queue.pop().value(), 1);
  EXPECT_EQ(queue.pop().value(), 2);
  EXPECT_FALSE(queue.pop().has_value());
}

TEST(BoundedQueue, AbandonReleasesABlockedProducer) {
  BoundedQueue<int> queue(1);
  queue.push(0);
  bool accepted = true;
  std::thread producer([&] { accepted = queue.push(1); });  // blocks: the queue is full
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  queue.abandon();
  producer.join();
  EXPECT_FALSE(accepted);
  EXPECT_FALSE(queue.pop().has_value());
}

TEST(BoundedQueue, ZeroCapacityIsRejected) {
  EXPECT_THROW(BoundedQueue<int>(0), std::invalid_argument);
}

}  // namespace
}  // namespace supervins
