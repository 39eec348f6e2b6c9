// Which topic and QoS profile each message type uses: Writer<T>/Reader<T> take them from here.
#pragma once

#include "proxbase/comms/qos.hpp"
#include "proxbase/comms/types.hpp"

namespace proxbase::comms {

template <class T>
struct TopicTraits;  // undefined for types that are not proxbase topics

#define PROXBASE_COMMS_TOPIC(Type, c_type, topic_name, qos_fn)                       \
  template <>                                                                         \
  struct TopicTraits<msg::Type> {                                                     \
    static constexpr const char* kName = topic_name;                                  \
    static const dds_topic_descriptor_t* descriptor() { return &c_type##_desc; }      \
    static QosProfile qos() { return qos_fn(); }                                      \
  };

PROXBASE_COMMS_TOPIC(ComfortRadius, proxbase_msgs_msg_dds__ComfortRadius_, topic::kComfortRadius,
                     qos::state)
PROXBASE_COMMS_TOPIC(Stop, proxbase_msgs_msg_dds__Stop_, topic::kStop, qos::stop)
PROXBASE_COMMS_TOPIC(Reset, proxbase_msgs_msg_dds__Reset_, topic::kReset, qos::reset)
PROXBASE_COMMS_TOPIC(PersonPose, proxbase_msgs_msg_dds__PersonPose_, topic::kPersonPose,
                     qos::sensor)
PROXBASE_COMMS_TOPIC(Room, proxbase_msgs_msg_dds__Room_, topic::kRoom, qos::latched_state)
PROXBASE_COMMS_TOPIC(ApproachCommand, proxbase_msgs_msg_dds__ApproachCommand_,
                     topic::kApproachCommand, qos::command)
PROXBASE_COMMS_TOPIC(BaseState, proxbase_msgs_msg_dds__BaseState_, topic::kBaseState, qos::state)
PROXBASE_COMMS_TOPIC(StopEvent, proxbase_msgs_msg_dds__StopEvent_, topic::kStopEvent, qos::event)
PROXBASE_COMMS_TOPIC(SessionPrompt, proxbase_msgs_msg_dds__SessionPrompt_, topic::kSessionPrompt,
                     qos::latched_state)
PROXBASE_COMMS_TOPIC(SessionAnswer, proxbase_msgs_msg_dds__SessionAnswer_, topic::kSessionAnswer,
                     qos::command)

#undef PROXBASE_COMMS_TOPIC

}  // namespace proxbase::comms
