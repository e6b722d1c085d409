# Intent parsing, utterance by utterance (tests/agent/test_intents.py runs it with the real
# MiniLM encoder and wants >= 97 % fully correct).
#
# Each case: `say` (the utterance; `as` the speaker, default Alex) and what parse() must give.
# `kind` and `match` (the known object's id, or null) are always checked, and so is `other`
# (other_owner_match's id, default null); every other key is checked where given:
# question, object_phrase, owner, general_indicator, new_name, speaker, candidates (ids, any
# order, for ambiguous phrases), how (of the match), reason (invalid).
# `say` may be {repeat: text, times: n} for long inputs.

speaker: Alex
owners: [Alex, Sam, Anna]
known:
  - {id: alex-pills, owner: Alex, name: sleeping pills,
     paraphrases: [pills I take at night, sleep medication]}
  - {id: alex-coffee-mug, owner: Alex, name: coffee mug}
  - {id: alex-travel-mug, owner: Alex, name: travel mug}
  - {id: alex-keys, owner: Alex, name: house keys}
  - {id: alex-wallet, owner: Alex, name: wallet}
  - {id: sam-vitamins, owner: Sam, name: vitamins}
  - {id: sam-glasses-case, owner: Sam, name: glasses case}
  - {id: sam-phone, owner: Sam, name: phone}
  - {id: sam-wallet, owner: Sam, name: wallet}
  - {id: anna-keys, owner: Anna, name: keys}

cases:
  # --- teach ---------------------------------------------------------------------------------
  - {say: "this is my sleeping pills", kind: teach, object_phrase: sleeping pills, owner: Alex,
     general_indicator: the object in front, match: alex-pills, how: name}
  - {say: "the blue mug on the left is my coffee mug", kind: teach, object_phrase: coffee mug,
     owner: Alex, general_indicator: the blue mug on the left, match: alex-coffee-mug}
  - {say: "remember this as Anna's keys", kind: teach, object_phrase: keys, owner: Anna,
     general_indicator: the object in front, match: anna-keys}
  - {say: "these are my reading glasses", kind: teach, object_phrase: reading glasses,
     owner: Alex, general_indicator: the object in front, match: null}
  - {say: "call this my lucky mug", kind: teach, object_phrase: lucky mug, owner: Alex,
     match: null}
  - {say: "This is my new phone", kind: teach, object_phrase: new phone, owner: Alex, match: null}
  - {say: "that's Sam's phone", kind: teach, object_phrase: phone, owner: Sam, match: sam-phone}
  - {say: "here is my passport", kind: teach, object_phrase: passport, owner: Alex, match: null}
  - {say: "meet my teddy bear", as: Sam, kind: teach, object_phrase: teddy bear, owner: Sam,
     match: null}
  - {say: "this one is my lucky charm", kind: teach, object_phrase: lucky charm, owner: Alex,
     match: null}
  - {say: "remember that this is my blue scarf", kind: teach, object_phrase: blue scarf,
     owner: Alex, general_indicator: the object in front, match: null}
  - {say: "the red thing on the right is Anna's hairbrush", kind: teach,
     object_phrase: hairbrush, owner: Anna, general_indicator: the red thing on the right,
     match: null}
  - {say: "my travel mug is the white one in front", kind: teach, object_phrase: travel mug,
     owner: Alex, general_indicator: the white one in front, match: alex-travel-mug}
  - {say: "this belongs to Anna", kind: teach, owner: Anna, object_phrase: null, match: null}
  - {say: "this is mine", kind: teach, owner: Alex, object_phrase: null, match: null}
  - {say: "thsi is my tv remote", kind: teach, object_phrase: tv remote, owner: Alex,
     match: null}
  - {say: "It's my umbrella", kind: teach, object_phrase: umbrella, owner: Alex, match: null}
  - {say: "learn this as my work badge", kind: teach, object_phrase: work badge, owner: Alex,
     match: null}
  - {say: "these here are Tom's headphones", kind: teach, object_phrase: headphones, owner: Tom,
     match: null}
  - {say: "this is the coffee mug", kind: teach, object_phrase: coffee mug, owner: Alex,
     match: alex-coffee-mug}
  - {say: "I want you to remember this as my gym bag", kind: teach, object_phrase: gym bag,
     owner: Alex, match: null}
  - {say: "so this is my water bottle", kind: teach, object_phrase: water bottle, owner: Alex,
     match: null}
  - {say: "this is my walet", kind: teach, object_phrase: walet, owner: Alex, match: alex-wallet,
     how: fuzzy}
  - {say: "look, this one here is my bike helmet", kind: teach, object_phrase: bike helmet,
     owner: Alex, match: null}
  - {say: "ok so these r my earphones", kind: teach, object_phrase: earphones, owner: Alex,
     match: null}

  # --- inspect: where ------------------------------------------------------------------------
  - {say: "where is my wallet?", kind: inspect, question: where, object_phrase: wallet,
     owner: Alex, match: alex-wallet, how: name}
  - {say: "where's my walet", kind: inspect, question: where, match: alex-wallet, how: fuzzy}
  - {say: "whre are my keys", kind: inspect, question: where, object_phrase: keys, owner: Alex,
     match: alex-keys}
  - {say: "where are Anna's keys?", kind: inspect, question: where, owner: Anna,
     match: anna-keys}
  - {say: "where did I put my sleeping pills", kind: inspect, question: where, match: alex-pills}
  - {say: "can you find my phone", as: Sam, kind: inspect, question: where, owner: Sam,
     match: sam-phone}
  - {say: "find my coffee mug", kind: inspect, question: where, match: alex-coffee-mug}
  - {say: "look for the pills I take at night", kind: inspect, question: where,
     object_phrase: pills i take at night, owner: Alex, match: alex-pills, how: paraphrase}
  - {say: "do you know where my house keys are", kind: inspect, question: where,
     match: alex-keys}
  - {say: "where is the sleep medication", kind: inspect, question: where, owner: null,
     match: alex-pills, how: paraphrase}
  - {say: "wheres my phone", kind: inspect, question: where, owner: Alex, match: null,
     other: sam-phone}
  - {say: "I can't find my wallet", kind: inspect, question: where, match: alex-wallet}
  - {say: "show me where my travel mug is", kind: inspect, question: where,
     match: alex-travel-mug}
  - {say: "where is it?", kind: inspect, question: where, object_phrase: null, match: null}
  - {say: "where are my vitamins", kind: inspect, question: where, owner: Alex, match: null,
     other: sam-vitamins}
  - {say: "where did I leave the medicine that helps me sleep", kind: inspect, question: where,
     owner: Alex, match: alex-pills, how: semantic}
  - {say: "Where’s my wallet?", kind: inspect, question: where, match: alex-wallet}
  - {say: "wher did i put my hous keys", kind: inspect, question: where, match: alex-keys,
     how: fuzzy}
  - {say: "my keys, where are they?", kind: inspect, question: where, owner: Alex,
     match: alex-keys}
  - {say: "i've misplaced my phone", as: Sam, kind: inspect, question: where, owner: Sam,
     match: sam-phone}

  # --- inspect: see --------------------------------------------------------------------------
  - {say: "do you see my keys?", kind: inspect, question: see, object_phrase: keys, owner: Alex,
     match: alex-keys}
  - {say: "can you see Sam's wallet", kind: inspect, question: see, owner: Sam,
     match: sam-wallet}
  - {say: "is my coffee mug on the table?", kind: inspect, question: see,
     object_phrase: coffee mug, match: alex-coffee-mug}
  - {say: "are Anna's keys here", kind: inspect, question: see, owner: Anna, match: anna-keys}
  - {say: "have you seen my phone", as: Sam, kind: inspect, question: see, match: sam-phone}
  - {say: "do u see my walet", kind: inspect, question: see, match: alex-wallet}
  - {say: "any sign of my vitamins?", as: Sam, kind: inspect, question: see,
     match: sam-vitamins}
  - {say: "is there a mug on the table", kind: inspect, question: see, object_phrase: mug,
     owner: null, match: null, candidates: [alex-coffee-mug, alex-travel-mug]}
  - {say: "is my wallet anywhere in sight", kind: inspect, question: see, match: alex-wallet}
  - {say: "can you spot my travel mug", kind: inspect, question: see, match: alex-travel-mug}

  # --- inspect: what is this -----------------------------------------------------------------
  - {say: "what is this?", kind: inspect, question: what_is_this, object_phrase: null,
     match: null}
  - {say: "what's that", kind: inspect, question: what_is_this, match: null}
  - {say: "whose is this", kind: inspect, question: what_is_this, match: null}
  - {say: "is this my wallet?", kind: inspect, question: what_is_this, object_phrase: wallet,
     owner: Alex, match: alex-wallet}
  - {say: "what am I holding", kind: inspect, question: what_is_this, match: null}
  - {say: "do you know what this is", kind: inspect, question: what_is_this, match: null}
  - {say: "who does this belong to?", kind: inspect, question: what_is_this, match: null}
  - {say: "is this mine", kind: inspect, question: what_is_this, owner: Alex,
     object_phrase: null, match: null}
  - {say: "wat is this", kind: inspect, question: what_is_this, match: null}
  - {say: "is that Anna's keys", kind: inspect, question: what_is_this, owner: Anna,
     match: anna-keys}

  # --- inspect: which is mine ----------------------------------------------------------------
  - {say: "which one is mine?", kind: inspect, question: which_is_mine, owner: Alex,
     object_phrase: null, match: null}
  - {say: "which one is Sam's", kind: inspect, question: which_is_mine, owner: Sam, match: null}
  - {say: "which mug is mine", kind: inspect, question: which_is_mine, owner: Alex,
     object_phrase: mug, match: null, candidates: [alex-coffee-mug, alex-travel-mug]}
  - {say: "which of these is mine", kind: inspect, question: which_is_mine, owner: Alex,
     match: null}
  - {say: "which one is my wallet", kind: inspect, question: which_is_mine, owner: Alex,
     match: alex-wallet}
  - {say: "which one belongs to Anna?", kind: inspect, question: which_is_mine, owner: Anna,
     match: null}
  - {say: "what here is mine", kind: inspect, question: which_is_mine, owner: Alex, match: null}
  - {say: "can you tell me which one is mine", kind: inspect, question: which_is_mine,
     owner: Alex, match: null}

  # --- inspect: what do you know -------------------------------------------------------------
  - {say: "what do you know about my glasses?", kind: inspect, question: what_do_you_know,
     object_phrase: glasses, owner: Alex, match: null}
  - {say: "what do you know about my wallet", kind: inspect, question: what_do_you_know,
     match: alex-wallet}
  - {say: "tell me about Anna's keys", kind: inspect, question: what_do_you_know, owner: Anna,
     match: anna-keys}
  - {say: "describe my coffee mug", kind: inspect, question: what_do_you_know,
     match: alex-coffee-mug}
  - {say: "do you remember my house keys", kind: inspect, question: what_do_you_know,
     match: alex-keys}
  - {say: "what have you learned about my phone", as: Sam, kind: inspect,
     question: what_do_you_know, match: sam-phone}
  - {say: "how many pictures of my wallet do you have", kind: inspect,
     question: what_do_you_know, match: alex-wallet}
  - {say: "what info do you have on my glasses case", as: Sam, kind: inspect,
     question: what_do_you_know, match: sam-glasses-case}
  - {say: "what do you know about Sam's vitamins", kind: inspect, question: what_do_you_know,
     owner: Sam, match: sam-vitamins}

  # --- fetch ---------------------------------------------------------------------------------
  - {say: "get my wallet", kind: fetch, object_phrase: wallet, owner: Alex, match: alex-wallet,
     how: name}
  - {say: "bring me the pills I take at night", kind: fetch, object_phrase: pills i take at night,
     owner: Alex, match: alex-pills, how: paraphrase}
  - {say: "hand me Tom's glasses", kind: fetch, object_phrase: glasses, owner: Tom, match: null}
  - {say: "could you grab my mug pls", kind: fetch, object_phrase: mug, owner: Alex, match: null,
     candidates: [alex-coffee-mug, alex-travel-mug]}
  - {say: "brng me my keys", kind: fetch, owner: Alex, match: alex-keys}
  - {say: "gte my wallet", kind: fetch, match: alex-wallet}
  - {say: "fetch my sleping pils", kind: fetch, owner: Alex, match: alex-pills, how: fuzzy}
  - {say: "bring me the medicine that helps me sleep", kind: fetch, owner: Alex,
     match: alex-pills, how: semantic}
  - {say: "get me my sleep meds", kind: fetch, owner: Alex, match: alex-pills}
  - {say: "grab Sam's phone", kind: fetch, owner: Sam, match: sam-phone}
  - {say: "give me my vitamins", kind: fetch, owner: Alex, match: null, other: sam-vitamins}
  - {say: "get my vitamins", as: Sam, kind: fetch, owner: Sam, match: sam-vitamins}
  - {say: "get the wallet", kind: fetch, owner: null, match: alex-wallet}
  - {say: "get the wallet", as: Anna, kind: fetch, owner: null, match: null,
     candidates: [alex-wallet, sam-wallet]}
  - {say: "pass me my house keys", kind: fetch, match: alex-keys}
  - {say: "I need my wallet", kind: fetch, match: alex-wallet}
  - {say: "can I have my travel mug", kind: fetch, match: alex-travel-mug}
  - {say: "my wallet please", kind: fetch, owner: Alex, match: alex-wallet}
  - {say: "Anna's keys!", kind: fetch, owner: Anna, match: anna-keys}
  - {say: "go get my phone", as: Sam, kind: fetch, match: sam-phone}
  - {say: "would you please fetch my coffee mug for me", kind: fetch, match: alex-coffee-mug}
  - {say: "pick up my wallet", kind: fetch, match: alex-wallet}
  - {say: "bring it to me", kind: fetch, object_phrase: null, match: null}
  - {say: "any chance you could bring over my wallet?", kind: fetch, owner: Alex,
     match: alex-wallet}
  - {say: "be a dear and get me my house keys", kind: fetch, match: alex-keys}
  - {say: "hand over my walet", kind: fetch, match: alex-wallet}
  - {say: "grab my keys", as: Sam, kind: fetch, owner: Sam, match: null, other: anna-keys}
  - {say: "gimme my phone", as: Sam, kind: fetch, match: sam-phone}
  - {say: "fecth my wallet", kind: fetch, match: alex-wallet}
  - {say: "get me the sleep medication", kind: fetch, owner: null, match: alex-pills,
     how: paraphrase}
  - {say: "bring me the vitamins", kind: fetch, owner: null, match: sam-vitamins}
  - {say: "i could really use my house keys right now", kind: fetch, match: alex-keys}
  - {say: "hook me up with my wallet", kind: fetch, match: alex-wallet}
  - {say: "bring me my coffee cup", kind: fetch, match: alex-coffee-mug, how: semantic}
  - {say: "Could you please bring me my phone?", as: Sam, kind: fetch, match: sam-phone}
  - {say: "get my wallet and be quick", kind: fetch, match: alex-wallet}
  - {say: "grab Sam's wallet", kind: fetch, owner: Sam, match: sam-wallet}
  - {say: "bring me my glasses case", as: Anna, kind: fetch, owner: Anna, match: null,
     other: sam-glasses-case}
  - {say: "get the cup I drink my coffee from", kind: fetch, owner: Alex,
     match: alex-coffee-mug, how: semantic}

  # --- paraphrases never stored, and near misses that must not match -------------------------
  - {say: "bring me my cellphone", as: Sam, kind: fetch, match: sam-phone, how: semantic}
  - {say: "where is my mobile", as: Sam, kind: inspect, question: where, match: sam-phone,
     how: semantic}
  - {say: "get my spectacles case", as: Sam, kind: fetch, match: sam-glasses-case,
     how: semantic}
  - {say: "bring me my multivitamin", as: Sam, kind: fetch, match: sam-vitamins}
  - {say: "fetch the keys to my house", kind: fetch, owner: Alex, match: alex-keys,
     how: semantic}
  - {say: "get the mug I take on trips", kind: fetch, owner: Alex, match: alex-travel-mug,
     how: semantic}
  - {say: "bring me the stuff that helps me sleep", kind: fetch, owner: Alex, match: alex-pills,
     how: semantic}
  - {say: "where are my sleeping tablets", kind: inspect, question: where, match: alex-pills}
  - {say: "do you see my night pills", kind: inspect, question: see, match: alex-pills}
  - {say: "get my reading glasses", as: Sam, kind: fetch, object_phrase: reading glasses,
     match: null}
  - {say: "bring me my earphones", as: Sam, kind: fetch, match: null}
  - {say: "where is my passport", kind: inspect, question: where, match: null}
  - {say: "get my lucky mug", kind: fetch, object_phrase: lucky mug, match: null}
  - {say: "grab my coffee", kind: fetch, object_phrase: coffee, match: null}
  - {say: "get my blue mug", kind: fetch, object_phrase: blue mug, match: null,
     candidates: [alex-coffee-mug, alex-travel-mug]}
  - {say: "get my blue coffee mug", kind: fetch, match: alex-coffee-mug}
  - {say: "get my wallet and my keys", kind: fetch, match: null,
     candidates: [alex-wallet, alex-keys]}

  # --- list ----------------------------------------------------------------------------------
  - {say: "what do you know?", kind: list, owner: null, match: null}
  - {say: "list my things", kind: list, owner: Alex, match: null}
  - {say: "what have I shown you", kind: list, owner: null, match: null}
  - {say: "list Sam's things", kind: list, owner: Sam, match: null}
  - {say: "what do you know about me", kind: list, owner: Alex, match: null}
  - {say: "what's mine", kind: list, owner: Alex, match: null}
  - {say: "show me everything you know", kind: list, owner: null, match: null}
  - {say: "what objects do you know", kind: list, owner: null, match: null}
  - {say: "what does Anna have", kind: list, owner: Anna, match: null}
  - {say: "what stuff of mine have you learned", kind: list, owner: Alex, match: null}
  - {say: "lsit everything", kind: list, owner: null, match: null}
  - {say: "what do you know about Sam", kind: list, owner: Sam, match: null}

  # --- forget --------------------------------------------------------------------------------
  - {say: "forget my wallet", kind: forget, object_phrase: wallet, owner: Alex,
     match: alex-wallet}
  - {say: "delete Anna's keys", kind: forget, owner: Anna, match: anna-keys}
  - {say: "remove my travel mug from your memory", kind: forget, match: alex-travel-mug}
  - {say: "forget about my phone", as: Sam, kind: forget, match: sam-phone}
  - {say: "please erase the sleep medication", kind: forget, match: alex-pills}
  - {say: "don't remember my coffee mug anymore", kind: forget, match: alex-coffee-mug}
  - {say: "forgt my wallet", kind: forget, match: alex-wallet}
  - {say: "forget my vitamins", kind: forget, owner: Alex, match: null, other: sam-vitamins}
  - {say: "please wipe my wallet from your memory", kind: forget, match: alex-wallet}

  # --- rename --------------------------------------------------------------------------------
  - {say: "rename my travel mug to thermos", kind: rename, new_name: thermos, owner: Alex,
     match: alex-travel-mug}
  - {say: "call my wallet my purse from now on", kind: rename, object_phrase: wallet,
     new_name: purse, owner: Alex, match: alex-wallet}
  - {say: "rename Anna's keys to car keys", kind: rename, owner: Anna, new_name: car keys,
     match: anna-keys}
  - {say: "from now on call my coffee mug the big mug", kind: rename, new_name: big mug,
     match: alex-coffee-mug}
  - {say: "change the name of my phone to work phone", as: Sam, kind: rename,
     new_name: work phone, match: sam-phone}
  - {say: "my house keys should be called front door keys", kind: rename,
     new_name: front door keys, match: alex-keys}
  - {say: "refer to my sleeping pills as night pills", kind: rename, new_name: night pills,
     match: alex-pills}
  - {say: "rename my mug to tea mug", kind: rename, new_name: tea mug, match: null,
     candidates: [alex-coffee-mug, alex-travel-mug]}

  # --- correct -------------------------------------------------------------------------------
  - {say: "no, that's not my wallet — it's the other one", kind: correct, object_phrase: wallet,
     owner: Alex, general_indicator: the other one, match: alex-wallet}
  - {say: "wrong one, it's the blue one", kind: correct, general_indicator: the blue one,
     object_phrase: null, match: null}
  - {say: "that's Sam's, not mine", kind: correct, owner: Sam, object_phrase: null, match: null}
  - {say: "not that one, the one on the right", kind: correct,
     general_indicator: the one on the right, match: null}
  - {say: "no, I meant my house keys", kind: correct, owner: Alex, match: alex-keys}
  - {say: "that's not mine", kind: correct, match: null}
  - {say: "the other one", kind: correct, general_indicator: the other one, match: null}
  - {say: "no, the left one", kind: correct, general_indicator: the left one, match: null}
  - {say: "nope, it's Anna's keys", kind: correct, owner: Anna, match: anna-keys}
  - {say: "you got the wrong one", kind: correct, match: null}
  - {say: "no no, that's my travel mug", kind: correct, owner: Alex, match: alex-travel-mug}
  - {say: "that is not my coffee mug, it's the white one", kind: correct, owner: Alex,
     general_indicator: the white one, match: alex-coffee-mug}

  # --- cancel / stop -------------------------------------------------------------------------
  - {say: "stop!", kind: stop, match: null}
  - {say: "STOP STOP STOP", kind: stop, match: null}
  - {say: "halt", kind: stop, match: null}
  - {say: "freeze", kind: stop, match: null}
  - {say: "stop right there", kind: stop, match: null}
  - {say: "stpo", kind: stop, match: null}
  - {say: "no, stop", kind: stop, match: null}
  - {say: "wait!", kind: stop, match: null}
  - {say: "cancel that", kind: cancel, match: null}
  - {say: "never mind", kind: cancel, match: null}
  - {say: "nevermind", kind: cancel, match: null}
  - {say: "forget it", kind: cancel, match: null}
  - {say: "scratch that", kind: cancel, match: null}
  - {say: "oh never mind", kind: cancel, match: null}
  - {say: "cancel", kind: cancel, match: null}
  - {say: "actually don't do that", kind: cancel, match: null}

  # --- yes / no ------------------------------------------------------------------------------
  - {say: "yes", kind: "yes", match: null}
  - {say: "yep sure", kind: "yes", match: null}
  - {say: "Yeah!", kind: "yes", match: null}
  - {say: "ok", kind: "yes", match: null}
  - {say: "yes please", kind: "yes", match: null}
  - {say: "that's right", kind: "yes", match: null}
  - {say: "sure thing", kind: "yes", match: null}
  - {say: "no", kind: "no", match: null}
  - {say: "nope", kind: "no", match: null}
  - {say: "nah", kind: "no", match: null}
  - {say: "no thanks", kind: "no", match: null}
  - {say: "Nope.", kind: "no", match: null}

  # --- help ----------------------------------------------------------------------------------
  - {say: "help", kind: help, match: null}
  - {say: "what can you do?", kind: help, match: null}
  - {say: "how does this work", kind: help, match: null}
  - {say: "Help!", kind: help, match: null}
  - {say: "what can I say", kind: help, match: null}
  - {say: "how do I teach you something", kind: help, match: null}
  - {say: "hlep", kind: help, match: null}

  # --- identify ------------------------------------------------------------------------------
  - {say: "this is Anna speaking", kind: identify, speaker: Anna, match: null}
  - {say: "I'm Tom", kind: identify, speaker: Tom, match: null}
  - {say: "it's Anna here", kind: identify, speaker: Anna, match: null}
  - {say: "my name is Sam", kind: identify, speaker: Sam, match: null}
  - {say: "Sam here", kind: identify, speaker: Sam, match: null}
  - {say: "you're talking to anna now", kind: identify, speaker: Anna, match: null}
  - {say: "i am anna", kind: identify, speaker: Anna, match: null}
  - {say: "this is Anna", kind: identify, speaker: Anna, match: null}

  # --- invalid -------------------------------------------------------------------------------
  - {say: "", kind: invalid, reason: empty, match: null}
  - {say: "    ", kind: invalid, reason: empty, match: null}
  - {say: "\x00\x01\x02\x03\x04\x05", kind: invalid, match: null}
  - {say: {repeat: "get my wallet ", times: 400}, kind: invalid, reason: too long, match: null}
  - {say: {repeat: "a", times: 5000}, kind: invalid, reason: too long, match: null}
  - {say: "asdfghjkl", kind: invalid, match: null}
  - {say: "!!!???", kind: invalid, match: null}
  - {say: "😀😀😀", kind: invalid, match: null}
  - {say: "qwerty asdf zxcv", kind: invalid, match: null}
  - {say: "\uFFFD\uFFFD\uFFFD\uFFFD garbage", kind: invalid, match: null}
  - {say: "12345", kind: invalid, match: null}
  - {say: "\x1b\x1b\x07\x08\x0e\x0f\x10\x11ab", kind: invalid, match: null}

  # --- control characters and unicode are cleaned, not fatal ----------------------------------
  - {say: "get my\x00 wallet\x07", kind: fetch, match: alex-wallet}
  - {say: "\x1b[31mstop\x1b[0m", kind: stop, match: null}
  - {say: "where is my\u200b wallet", kind: inspect, question: where, match: alex-wallet}
  - {say: "ｗｈｅｒｅ ｉｓ ｍｙ ｗａｌｌｅｔ", kind: inspect, question: where, match: alex-wallet}
  - {say: "  GET   MY\tWALLET  ", kind: fetch, match: alex-wallet}

  # --- unknown -------------------------------------------------------------------------------
  - {say: "what's the weather like today", kind: unknown, match: null}
  - {say: "tell me a joke", kind: unknown, match: null}
  - {say: "I like turtles", kind: unknown, match: null}
  - {say: "how old are you", kind: unknown, match: null}
  - {say: "play some music", kind: unknown, match: null}
  - {say: "what time is it", kind: unknown, match: null}
  - {say: "i'm tired", kind: unknown, match: null}
  - {say: "I'm back", kind: unknown, match: null}
  - {say: "turn on the lights in the kitchen", kind: unknown, match: null}
  - {say: "the cat is sleeping on the sofa", kind: unknown, match: null}

  # --- a second batch, written after the parser as a held-out check --------------------------
  - {say: "This is my toothbrush.", kind: teach, object_phrase: toothbrush, owner: Alex,
     general_indicator: the object in front, match: null}
  - {say: "these are Sam's car keys", kind: teach, object_phrase: car keys, owner: Sam,
     match: null}
  - {say: "that one on the left is my phone charger", kind: teach, object_phrase: phone charger,
     owner: Alex, general_indicator: that one on the left, match: null}
  - {say: "I'd like you to remember this as my favourite pen", kind: teach,
     object_phrase: favourite pen, owner: Alex, match: null}
  - {say: "remember this one: my pill box", kind: teach, object_phrase: pill box, owner: Alex,
     match: null}
  - {say: "it's Anna's", kind: teach, owner: Anna, object_phrase: null, match: null}
  - {say: "here are my car keys", kind: teach, object_phrase: car keys, owner: Alex, match: null}
  - {say: "This object is my grandmother's ring", kind: teach, owner: Alex,
     general_indicator: the object in front, match: null}
  - {say: "note this is Tom's lunch box", kind: teach, object_phrase: lunch box, owner: Tom,
     match: null}
  - {say: "the green bottle is my water bottle", kind: teach, object_phrase: water bottle,
     owner: Alex, general_indicator: the green bottle, match: null}
  - {say: "where did my keys go", kind: inspect, question: where, match: alex-keys}
  - {say: "have you got eyes on my wallet", kind: inspect, question: see, match: alex-wallet}
  - {say: "is Sam's phone on the table", kind: inspect, question: see, owner: Sam,
     match: sam-phone}
  - {say: "do you see the coffee mug", kind: inspect, question: see, match: alex-coffee-mug}
  - {say: "can you see anything of mine", kind: inspect, question: see, owner: Alex,
     object_phrase: null, match: null}
  - {say: "what do you know about the travel mug", kind: inspect, question: what_do_you_know,
     match: alex-travel-mug}
  - {say: "whose mug is this", kind: inspect, question: what_is_this, object_phrase: mug,
     match: null, candidates: [alex-coffee-mug, alex-travel-mug]}
  - {say: "tell me what you know about my pills", kind: inspect, question: what_do_you_know,
     match: alex-pills}
  - {say: "which of these belongs to me", kind: inspect, question: which_is_mine, owner: Alex,
     match: null}
  - {say: "where might my glasses case be", as: Sam, kind: inspect, question: where,
     match: sam-glasses-case}
  - {say: "where's the phone", kind: inspect, question: where, owner: null, match: sam-phone}
  - {say: "is this Sam's?", kind: inspect, question: what_is_this, owner: Sam, match: null}
  - {say: "what is that thing", kind: inspect, question: what_is_this, match: null}
  - {say: "do you have my wallet in memory", kind: inspect, question: what_do_you_know,
     match: alex-wallet}
  - {say: "please bring my pills", kind: fetch, match: alex-pills}
  - {say: "I want my coffee mug", kind: fetch, match: alex-coffee-mug}
  - {say: "get me Anna's keys please", kind: fetch, owner: Anna, match: anna-keys}
  - {say: "bring the wallet to me", kind: fetch, owner: null, match: alex-wallet}
  - {say: "could you hand me the vitamins", as: Sam, kind: fetch, match: sam-vitamins}
  - {say: "grab the travel mug for me", kind: fetch, match: alex-travel-mug}
  - {say: "bring my stuff for sleeping", kind: fetch, match: alex-pills, how: semantic}
  - {say: "my house keys, please", kind: fetch, match: alex-keys}
  - {say: "I need the pills I take at night", kind: fetch, match: alex-pills}
  - {say: "get the phone", kind: fetch, owner: null, match: sam-phone}
  - {say: "pls get my keyz", kind: fetch, match: alex-keys, how: fuzzy}
  - {say: "bring over the coffee mug", kind: fetch, match: alex-coffee-mug}
  - {say: "can you pass the wallet", kind: fetch, match: alex-wallet}
  - {say: "fetch my medication", kind: fetch, match: alex-pills}
  - {say: "what do you remember?", kind: list, owner: null, match: null}
  - {say: "tell me everything you know", kind: list, owner: null, match: null}
  - {say: "what have you learned so far", kind: list, owner: null, match: null}
  - {say: "what do you know about Anna", kind: list, owner: Anna, match: null}
  - {say: "list all objects", kind: list, owner: null, match: null}
  - {say: "forget everything about my wallet", kind: forget, object_phrase: wallet,
     match: alex-wallet}
  - {say: "delete my phone from memory", as: Sam, kind: forget, match: sam-phone}
  - {say: "I don't have the travel mug anymore", kind: forget, match: alex-travel-mug}
  - {say: "erase Anna's keys", kind: forget, owner: Anna, match: anna-keys}
  - {say: "forget this", kind: forget, object_phrase: null, match: null}
  - {say: "rename the coffee mug as my tea mug", kind: rename, new_name: tea mug,
     match: alex-coffee-mug}
  - {say: "change my wallet's name to billfold", kind: rename, new_name: billfold,
     match: alex-wallet}
  - {say: "call my phone my work phone", as: Sam, kind: rename, new_name: work phone,
     match: sam-phone}
  - {say: "let's call the travel mug the thermos", kind: rename, new_name: thermos,
     match: alex-travel-mug}
  - {say: "no, the one on the left", kind: correct, general_indicator: the one on the left,
     match: null}
  - {say: "not that, the red one", kind: correct, general_indicator: the red one, match: null}
  - {say: "that's not my mug", kind: correct, object_phrase: mug, owner: Alex, match: null,
     candidates: [alex-coffee-mug, alex-travel-mug]}
  - {say: "it's not mine, it's Anna's", kind: correct, owner: Anna, match: null}
  - {say: "wrong, try the other mug", kind: correct, general_indicator: the other mug,
     match: null}
  - {say: "no that's Anna's", kind: correct, owner: Anna, match: null}
  - {say: "nope, the blue one", kind: correct, general_indicator: the blue one, match: null}
  - {say: "stop it now", kind: stop, match: null}
  - {say: "please stop", kind: stop, match: null}
  - {say: "emergency stop", kind: stop, match: null}
  - {say: "abort", kind: stop, match: null}
  - {say: "wait, stop", kind: stop, match: null}
  - {say: "forget about it", kind: cancel, match: null}
  - {say: "cancel the request", kind: cancel, match: null}
  - {say: "don't bother", kind: cancel, match: null}
  - {say: "yes, that one", kind: "yes", match: null}
  - {say: "yeah sure", kind: "yes", match: null}
  - {say: "correct", kind: "yes", match: null}
  - {say: "absolutely", kind: "yes", match: null}
  - {say: "nah thanks", kind: "no", match: null}
  - {say: "no way", kind: "no", match: null}
  - {say: "I need help", kind: help, match: null}
  - {say: "what are your commands", kind: help, match: null}
  - {say: "how do I use this", kind: help, match: null}
  - {say: "Hi, I'm Anna", kind: identify, speaker: Anna, match: null}
  - {say: "Tom speaking", kind: identify, speaker: Tom, match: null}
  - {say: "it's me, Sam", kind: identify, speaker: Sam, match: null}
  - {say: "switch user to Anna", kind: identify, speaker: Anna, match: null}
  - {say: "I'm Sam now", kind: identify, speaker: Sam, match: null}
  - {say: "zxcvbnm", kind: invalid, match: null}
  - {say: "...", kind: invalid, match: null}
  - {say: "what's your name", kind: unknown, match: null}
  - {say: "open the door", kind: unknown, match: null}
  - {say: "I love you", kind: unknown, match: null}
  - {say: "how is the weather in Paris", kind: unknown, match: null}
  - {say: "do a backflip", kind: unknown, match: null}
  - {say: "the mug is on the table", kind: unknown, match: null}

  # --- a third batch, held out: 48 of 50 right on the first run (fixed: "that's the wrong
  # mug", "never mind that") -----------------------------------------------------------
  - {say: "this right here is my charger", kind: teach, object_phrase: charger, owner: Alex,
     match: null}
  - {say: "These are Anna's sunglasses", kind: teach, object_phrase: sunglasses, owner: Anna,
     match: null}
  - {say: "remember: this is my hat", kind: teach, object_phrase: hat, owner: Alex, match: null}
  - {say: "the small box in the middle is my jewellery box", kind: teach,
     object_phrase: jewellery box, general_indicator: the small box in the middle, match: null}
  - {say: "label this as Sam's notebook", kind: teach, object_phrase: notebook, owner: Sam,
     match: null}
  - {say: "where are my house keys??", kind: inspect, question: where, match: alex-keys}
  - {say: "where have my vitamins gone", as: Sam, kind: inspect, question: where,
     match: sam-vitamins}
  - {say: "locate Anna's keys", kind: inspect, question: where, match: anna-keys}
  - {say: "can u find my wallet plz", kind: inspect, question: where, match: alex-wallet}
  - {say: "do you see my coffe mug", kind: inspect, question: see, match: alex-coffee-mug}
  - {say: "is the travel mug on the table", kind: inspect, question: see, match: alex-travel-mug}
  - {say: "can you see my phone", kind: inspect, question: see, match: null, other: sam-phone}
  - {say: "what's this thing?", kind: inspect, question: what_is_this, match: null}
  - {say: "is this my coffee mug", kind: inspect, question: what_is_this, match: alex-coffee-mug}
  - {say: "which of these is Anna's", kind: inspect, question: which_is_mine, owner: Anna,
     match: null}
  - {say: "which one's mine", kind: inspect, question: which_is_mine, owner: Alex, match: null}
  - {say: "what do you know about my sleeping pills", kind: inspect, question: what_do_you_know,
     match: alex-pills}
  - {say: "bring me my wallet please", kind: fetch, match: alex-wallet}
  - {say: "grab me the house keys", kind: fetch, match: alex-keys}
  - {say: "fetch Anna's keys for her", kind: fetch, owner: Anna, match: anna-keys}
  - {say: "bring me the tablets that help me sleep", kind: fetch, match: alex-pills}
  - {say: "get my mobile phone", as: Sam, kind: fetch, match: sam-phone}
  - {say: "hand me my vitamins", as: Sam, kind: fetch, match: sam-vitamins}
  - {say: "I'd like my travel mug", kind: fetch, match: alex-travel-mug}
  - {say: "bring my wallet over here", kind: fetch, match: alex-wallet}
  - {say: "get me my glases case", as: Sam, kind: fetch, match: sam-glasses-case}
  - {say: "what things of mine do you know", kind: list, owner: Alex, match: null}
  - {say: "list everything you know", kind: list, match: null}
  - {say: "what do you know about Sam's stuff", kind: list, owner: Sam, match: null}
  - {say: "forget the travel mug", kind: forget, match: alex-travel-mug}
  - {say: "delete everything about my coffee mug", kind: forget, match: alex-coffee-mug}
  - {say: "rename my wallet to money clip", kind: rename, new_name: money clip, match: alex-wallet}
  - {say: "call my house keys my home keys", kind: rename, new_name: home keys, match: alex-keys}
  - {say: "no, not that one", kind: correct, match: null}
  - {say: "that's the wrong mug", kind: correct, match: null}
  - {say: "that's not Anna's, it's mine", kind: correct, owner: Alex, match: null}
  - {say: "stop moving", kind: stop, match: null}
  - {say: "hold on", kind: stop, match: null}
  - {say: "never mind that", kind: cancel, match: null}
  - {say: "yup", kind: "yes", match: null}
  - {say: "go ahead", kind: "yes", match: null}
  - {say: "not really", kind: "no", match: null}
  - {say: "what can you help me with", kind: help, match: null}
  - {say: "hello, this is Sam", kind: identify, speaker: Sam, match: null}
  - {say: "Anna speaking", kind: identify, speaker: Anna, match: null}
  - {say: "jkjkjkjk", kind: invalid, match: null}
  - {say: "what's the time", kind: unknown, match: null}
  - {say: "make me a sandwich", kind: unknown, match: null}
  - {say: "where is the bathroom", kind: inspect, question: where, match: null}
  - {say: "who made you", kind: unknown, match: null}
