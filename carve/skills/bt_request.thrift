// The skill interface of carve, as the CARVE project (RobMoSys, IIT) defined it for
// the R1 robot: every behavior-tree leaf is a client of a "tick server" (a skill's glue
// code), and a blackboard service holds what the skills know about targets.
//
// Additions to the seed interface: the declared exception SkillError, thrown by every
// method (a handler that fails answers it instead of dropping the connection), the
// timed tick (server timestamps in the reply) and the name service.

enum ReturnStatus {
  BT_IDLE,
  BT_RUNNING,
  BT_SUCCESS,
  BT_FAILURE,
  BT_HALTED,
  BT_ERROR
}

// action_ID is unique per tree node (the node's uid); target names what the action is
// about ("kitchen", "bottle"), resources what it uses ("right_arm").
struct ActionID {
  1: string target;
  2: string resources;
  3: i32 action_ID;
}

typedef map<string, string> Params
typedef map<string, string> Data

exception SkillError {
  1: string message;
}

// The answer to a timed tick: received_ns and answered_ns are the server's wall clock
// (time.time_ns(), [ns] since the epoch) when the handler started and when it returned.
struct TickReply {
  1: ReturnStatus status;
  2: i64 received_ns;
  3: i64 answered_ns;
}

service BT_request {
  ReturnStatus request_tick(1: ActionID target, 2: Params params = {}) throws (1: SkillError error),
  TickReply request_tick_timed(1: ActionID target, 2: Params params = {}) throws (1: SkillError error),
  ReturnStatus request_halt(1: ActionID target, 2: Params params = {}) throws (1: SkillError error),
  ReturnStatus request_status(1: ActionID target) throws (1: SkillError error),
  bool request_initialize() throws (1: SkillError error),
  bool request_terminate() throws (1: SkillError error),
}

// The blackboard is a tick server too (CheckCondition / SetCondition / ResetCondition).
service BlackBoardWrapper extends BT_request {
  Data getData(1: string target) throws (1: SkillError error),
  bool setData(1: string target, 2: Data datum) throws (1: SkillError error),
  void clearData(1: string target) throws (1: SkillError error),
  void clearAll() throws (1: SkillError error),
  void resetData() throws (1: SkillError error),
  list<string> listTarget() throws (1: SkillError error),
}

struct Address {
  1: string host;
  2: i32 port;
}

// Where skill servers are: each registers its name ("/navigation_module") on start.
service NameService {
  void register_server(1: string name, 2: Address address) throws (1: SkillError error),
  void unregister_server(1: string name) throws (1: SkillError error),
  map<string, Address> list_servers() throws (1: SkillError error),
}
