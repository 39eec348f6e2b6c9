# Topic /proxemics/session_answer
int8 NO_ANSWER=-1
builtin_interfaces/Time stamp
uint32 trial_id
uint32 prompt_id
int8 answer_index        # 0, 1 or NO_ANSWER
string<=32 source
